# T_hat = w_d d + w_alpha alpha + w_gamma gamma (paper section 3.1), loaded by
# the motion controllers and the team node. Written by bench/calibrate.py; the
# values below until the first calibration are the theoretical ones for a
# 1 m/s robot with a 0.10 m wheel base (see cmsoccer_control/motion.py).
w_d: 1.0
w_alpha: 0.05
w_gamma: 0.1
