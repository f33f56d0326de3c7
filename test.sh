#!/usr/bin/env bash
# ./test.sh [pytest args]: bootstrap .venv on first use, then run the test suite.
# Exit status is pytest's, except that "no tests ran" (pytest's 5) is a failure.
set -euo pipefail
source "$(dirname "$0")/scripts/bootstrap.sh"
cd "$ROOT"
[ $# -eq 0 ] && set -- test/
set +e
python -m pytest -ra --timeout=600 "$@"
rc=$?
set -e
if [ $rc -eq 5 ]; then
  echo "test.sh: pytest collected no tests: that is a failure" >&2
  exit 1
fi
exit $rc
