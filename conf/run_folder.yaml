# @package _global_
# Composed by every entry point: its run folder is checked before Hydra writes anything (uav_torchrl.run_folder).
overwrite: false        # true: write into a hydra.run.dir that already holds files (the earlier run's files are replaced)
hydra:
  callbacks:
    run_folder:
      _target_: uav_torchrl.run_folder.RunFolderGuard
