# Main job until training lands: roll the batched env out under a simple policy, print metrics,
# save a picture of world 0's episode. `python -m uav_torchrl.rollout num_envs=64 env.size=200`
defaults:
  - env: default
  - run_folder
  - _self_
num_envs: 16            # worlds stepped together; one episode each
seed: 0
policy: prior           # prior (omega = phi_g - k_p phi_o, Sec 4.1) | cpp | random_walk | straight | oracle (true target bearing: a ceiling)
k_p: 10.0               # Table 1 avoidance coefficient of the prior policy
picture: true           # save outputs/.../episode_0.png of world 0
hydra:
  run:
    dir: outputs/rollout/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/rollout/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
