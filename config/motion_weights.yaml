# T_hat = w_d d + w_alpha alpha + w_gamma gamma (paper section 3.1), loaded by the motion
# controllers and the team node. Written by bench/calibrate.py, which measures the weights in the
# simulator through the real nodes (before the first calibration they were the theoretical 1.0,
# 0.05, 0.1 for a 1 m/s robot with a 0.10 m wheel base, see cmsoccer_control/motion.py).
# fit 2026-12-14 23:20 UTC: w_d=1.151 w_alpha=0.3619 w_gamma=0.621 by non-negative least squares of the time to reach the point (2 cm) on N=200 of 200 random targets (seed 11; the rest did not arrive within 8 s); median |T_hat-T|/T 9.2% with the previous weights, 8.6% with these; command: python bench/calibrate.py --n 200
w_d: 1.15079
w_alpha: 0.361879
w_gamma: 0.620989
