# evp-slam-run settings of `bench/run-all --loop-closing`: the defaults with loop closing on
# (SlamOptions, modules/slam/include/evp/slam/system/slam_options.h).
loop:
  enabled: true
