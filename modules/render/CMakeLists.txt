# evp_render: ground-imagery renderer of a downward pinhole camera over flat ground
# (plane-induced homography over a texture pyramid, exposure, noise, vignetting, motion blur),
# with scripted flight trajectories. No LCM, threads or files (except reading the ground image).
evp_add_library(evp_render
  SOURCES src/camera_intrinsics.cc src/procedural_texture.cc src/ground_texture.cc
          src/renderer.cc src/flight_path.cc
  LINKS evp_common Eigen3::Eigen ${OpenCV_LIBS})

# evp-render-flight: renders an offline dataset folder (docs/datasets.md) from a scenario file.
# Its library part writes files, so it lives beside the app, not in evp_render.
add_library(evp_render_flight STATIC apps/render_flight/render_flight.cc)
target_include_directories(evp_render_flight PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/apps/render_flight)
target_link_libraries(evp_render_flight PUBLIC evp_render PRIVATE evp_warnings)
evp_add_app(evp-render-flight SOURCES apps/render_flight/main.cc LINKS evp_render_flight)
