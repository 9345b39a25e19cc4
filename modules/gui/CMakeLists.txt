# evp_gui: the viewer's model (message ingestion, bounded histories, link events, snapshots)
# and its keyboard commands; no window, testable anywhere.
evp_add_library(evp_gui
  SOURCES src/viewer_model.cc src/mission_commands.cc
  LINKS evp_common evp_lcmtypes)

# evp_gui_window and evp-viewer: the MRPT scene, 2D panels, window and off-screen snapshot.
if(TARGET mrpt::gui AND TARGET mrpt::opengl)
  evp_add_library(evp_gui_window
    SOURCES src/plot_canvas.cc src/viewer_panels.cc src/scene_builder.cc src/viewer_app.cc
    LINKS evp_gui evp_transport mrpt::gui mrpt::opengl)
  evp_add_app(evp-viewer SOURCES apps/evp_viewer_main.cc LINKS evp_gui_window)
else()
  message(STATUS "gui: MRPT (mrpt-gui, mrpt-opengl) not found: building evp_gui only, "
                 "skipping evp_gui_window and evp-viewer")
endif()
