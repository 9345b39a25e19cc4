# evp_test_support: synthetic scenes, trajectories, network-namespace helper and test utilities
# shared by every module's tests.
file(GLOB SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(SUPPORT_SOURCES)
  add_library(evp_test_support STATIC ${SUPPORT_SOURCES})
else()
  add_library(evp_test_support INTERFACE)
endif()
target_include_directories(evp_test_support INTERFACE ${CMAKE_SOURCE_DIR}/tests)
if(SUPPORT_SOURCES)
  target_include_directories(evp_test_support PUBLIC ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(evp_test_support PUBLIC Eigen3::Eigen GTest::gtest ${OpenCV_LIBS} PRIVATE evp_warnings)
endif()
