# evp_camera: image sources (dataset folders, video, V4L2, network streams) and the image
# pipeline (resize, colour, JPEG, pacing). No LCM: evp-slam-run and tests use it directly.
evp_add_library(evp_camera
  SOURCES src/dataset_source.cc src/capture_source.cc src/source_factory.cc src/pipeline.cc
  LINKS evp_common opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)

# evp_camera_node: the camera on the bus (IMAGE out, MISSION_CMD in, STATUS).
evp_add_library(evp_camera_node
  SOURCES src/camera_node.cc
  LINKS evp_camera evp_transport)

evp_add_app(evp-camera SOURCES apps/evp_camera_main.cc LINKS evp_camera_node)

# evp_camera_sim: the simulated camera, rendering the ground from the simulator's true poses.
if(TARGET evp_render)
  evp_add_library(evp_camera_sim SOURCES src/sim_source.cc LINKS evp_camera evp_render)
endif()
