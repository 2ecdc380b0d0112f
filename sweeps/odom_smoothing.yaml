# odom_smoothing (slam.correlative and slam.icp: the half-width, in seconds, of the window over
# which the time along the odometry's path is fitted; 0: off) on the two benchmark logs, with
# loop closure behind both front ends; scored with the relations metric (eval_slam: the final
# trajectory; eval_frontend: the front end alone). 4 x 2 points x 2 logs = 16 runs.
#
#   build/bin/strata sweep sweeps/odom_smoothing.yaml --out out/odom_smoothing -j 2
#   python3 tools/sweep_table.py out/odom_smoothing eval_slam.trans_mean eval_slam.rot_mean_deg \
#     eval_frontend.trans_mean
#
# Intel's bag switches to the arrival lookup within its first minute (odom_lookup auto), where
# no smoothing applies: its rows move only with the scans before the switch.
sweep: odom-smoothing
version: 1
pipeline: pipelines/intel_slam.yaml
datasets:
  - name: intel
    path: ../shared/data/intel/intel.bag
    set:
      - log.path={data}
      - eval_slam.ground_truth=../shared/data/intel/intel.relations
      - eval_frontend.ground_truth=../shared/data/intel/intel.relations
  - name: mit_csail
    path: ../shared/data/mit-csail/mit-csail.clf
    set:
      - log.type=driver.carmen
      - log.path={data}
      - log.laser=auto
      - eval_slam.ground_truth=../shared/data/mit-csail/mit-csail.relations
      - eval_frontend.ground_truth=../shared/data/mit-csail/mit-csail.relations
axes:
  - name: frontend
    variants:
      - name: correlative
      - name: icp
        set: [slam.type=slam.icp]
  - name: smoothing
    variants:
      - name: off
        set: [slam.odom_smoothing=0]
      - name: s0.3
        set: [slam.odom_smoothing=0.3]
      - name: s0.6
      - name: s0.9
        set: [slam.odom_smoothing=0.9]
