evp_add_test(render_test SOURCES renderer_test.cc ground_texture_test.cc LINKS evp_render)
