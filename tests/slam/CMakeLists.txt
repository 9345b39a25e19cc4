# One test executable per *_test.cc: slam_<name>.
file(GLOB EVP_SLAM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${EVP_SLAM_TESTS})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${name})
  evp_add_test(slam_${name} SOURCES ${src} LINKS evp_slam evp_test_support)
endforeach()
# The system tests render their images.
if(TARGET slam_system)
  target_link_libraries(slam_system PRIVATE evp_render)
endif()

# The node's tests (evp-slam on memq://).
if(TARGET evp_slam_node AND TARGET evp_render)
  add_subdirectory(node)
endif()

# evp-slam-run's tests.
add_subdirectory(apps)
# The vocabulary, place-recognition and saved-map tests render their images too.
foreach(t slam_vocabulary slam_relocalization slam_loop_closing slam_map_io)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE evp_render)
  endif()
endforeach()
