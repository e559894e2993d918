# The default GP predictor: the paper's (Sec 3.3, Table 1, Sec 4.2) with two hand-overs beyond the paper when a
# prediction cannot start or has ended. Keys of uav_torchrl.predict.
w: 20                # input length: observed accelerations fed to the GP (Sec 4.2; Table 1 w_max = 30)
m: 10                # output length: accelerations predicted per GP call (Sec 4.2)
m_max: 20            # Table 1: predicted steps before giving up (autoregressive beyond m)
max_episodes: 50     # Sec 4.1: episodes of target data kept
sigma_thresh: 36.0   # stop predicting when the predicted position variance (cells^2) exceeds this
lengthscale: null    # RBF length-scale sigma; null = learned by marginal likelihood
noise: null          # observation noise variance of the GP; null = learned
learn_subset: 200    # pairs used to learn the hyper-parameters
learn_iters: 20      # Adam steps on the marginal likelihood
fit_pairs: 1500      # most recent pairs the GP is conditioned on
refit_every: 10      # finished episodes between refits
accel_window: 7      # positions per least-squares quadratic giving one observed acceleration (3 = raw 2nd difference)
velocity_window: 4   # positions per least-squares line giving the start velocity of a prediction
fallback_steps: 20            # beyond the paper: a loss the GP cannot plan (short track, unfitted GP) is predicted 20 steps at constant velocity (the paper: 0, search)
relocalise_steps: 150         # beyond the paper: a prediction that ends unseen hands over to an outward spiral round its last point, up to 150 steps (the paper: 0, search)
relocalise_spacing: 15.0      # cells between the spiral's rings
