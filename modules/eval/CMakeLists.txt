# evp_eval: trajectory readers (TUM, KITTI, EuRoC; a registry for more), association, Umeyama
# alignment, ATE and RPE, PNG figures drawn with OpenCV, and the evp-eval command line.
evp_add_library(evp_eval
  SOURCES src/trajectory.cc src/associate.cc src/align.cc src/metrics.cc src/plot.cc
          src/json.cc src/cli.cc
  LINKS evp_common Eigen3::Eigen ${OpenCV_LIBS})
# TrueType text in the figures when OpenCV's freetype module is installed (Hershey font otherwise).
if(TARGET opencv_freetype)
  target_link_libraries(evp_eval PRIVATE opencv_freetype)
  target_compile_definitions(evp_eval PRIVATE EVP_HAVE_FREETYPE)
endif()

add_subdirectory(lcm)
evp_add_app(evp-eval SOURCES apps/evp_eval_main.cc LINKS evp_eval evp_eval_lcm)
