// evp-slam-run: offline SLAM over a dataset folder. See slam_runner.h.
#include <iostream>

#include "evp/camera/image_source.h"
#include "evp/common/log.h"
#include "evp/common/options.h"
#include "slam_runner.h"

int main(int argc, char** argv) {
  evp::InitLogging("evp-slam-run", "warn");
  evp::slam::RunnerArgs args;
  try {
    if (!evp::slam::ParseRunnerArgs(argc, argv, &args)) return 0;
    evp::slam::RunSlam(args);
    return 0;
  } catch (const evp::ConfigError& e) {
    std::cerr << "evp-slam-run: " << e.what() << "\n";
    return 2;
  } catch (const evp::camera::SourceError& e) {
    std::cerr << "evp-slam-run: " << e.what() << "\n";
    return 2;
  }
}
