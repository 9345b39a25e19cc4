# evp_render: ground-imagery renderer of a downward pinhole camera over flat ground
# (plane-induced homography over a texture pyramid, exposure, noise, vignetting, motion blur),
# with scripted flight trajectories. No LCM, threads or files (except reading the ground image).
evp_add_library(evp_render
  SOURCES src/camera_intrinsics.cc src/procedural_texture.cc src/ground_texture.cc
          src/renderer.cc
  LINKS evp_common Eigen3::Eigen ${OpenCV_LIBS})
