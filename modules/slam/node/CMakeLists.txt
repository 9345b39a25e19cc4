# evp_slam_node: the SLAM system on the bus; evp-slam.
evp_add_library(evp_slam_node SOURCES src/slam_node.cc src/image_decode.cc
  LINKS evp_slam evp_transport)
evp_add_app(evp-slam SOURCES app/evp_slam_main.cc LINKS evp_slam_node)
