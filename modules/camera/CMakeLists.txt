# evp_camera: image sources (dataset folders, video, V4L2, network streams, and with
# modules/render the simulator's renderer) and the image pipeline (resize, colour, JPEG,
# pacing). No LCM: evp-slam-run and tests use it directly.
set(CAMERA_SOURCES src/dataset_source.cc src/capture_source.cc src/source_factory.cc src/pipeline.cc)
if(TARGET evp_render_flight)
  list(APPEND CAMERA_SOURCES src/sim_source.cc)
endif()
evp_add_library(evp_camera
  SOURCES ${CAMERA_SOURCES}
  LINKS evp_common opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
if(TARGET evp_render_flight)
  # "sim" source: scenario files (LoadScenario) rendered with evp_render.
  target_link_libraries(evp_camera PUBLIC evp_render_flight)
  target_compile_definitions(evp_camera PRIVATE EVP_CAMERA_HAS_SIM)
endif()

# evp_camera_node: the camera on the bus (IMAGE out, MISSION_CMD in, STATUS).
evp_add_library(evp_camera_node
  SOURCES src/camera_node.cc
  LINKS evp_camera evp_transport)

evp_add_app(evp-camera SOURCES apps/evp_camera_main.cc LINKS evp_camera_node)

# evp_camera_gt: the simulated camera driven by the simulator's GROUND_TRUTH poses (closed loop).
if(TARGET evp_render)
  evp_add_library(evp_camera_gt SOURCES src/ground_truth_camera.cc LINKS evp_camera evp_render)
  target_link_libraries(evp-camera PRIVATE evp_camera_gt)
  target_compile_definitions(evp-camera PRIVATE EVP_CAMERA_HAS_GT)
endif()
