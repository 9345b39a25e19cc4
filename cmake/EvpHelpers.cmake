# Small helpers so each module's CMakeLists.txt reads as a list of targets and their links.

# Warnings shared by every EVP target (an interface target, no global flags).
add_library(evp_warnings INTERFACE)
target_compile_options(evp_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(EVP_SANITIZE)
  target_compile_options(evp_warnings INTERFACE -fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer)
  target_link_options(evp_warnings INTERFACE -fsanitize=address,undefined)
  # Eigen assumes malloc is not 16-byte aligned under ASan and switches to its own aligned
  # allocator, whose free() reads a header that Debian's (unsanitized) Ceres never wrote when it
  # allocated the same Eigen objects: a heap-buffer-overflow in handmade_aligned_free, seen in
  # ceres::GradientChecker::ProbeResults. ASan's malloc on x86-64 is 16-byte aligned, as glibc's,
  # so keep the ABI the libraries were built with.
  target_compile_definitions(evp_warnings INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# evp_add_library(NAME SOURCES a.cc b.cc LINKS x y)
# A static library whose public headers live under modules/<module>/include.
function(evp_add_library name)
  cmake_parse_arguments(A "" "" "SOURCES;LINKS;PRIVATE_LINKS" ${ARGN})
  add_library(${name} STATIC ${A_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PUBLIC ${A_LINKS} PRIVATE evp_warnings ${A_PRIVATE_LINKS})
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# evp_add_app(NAME SOURCES main.cc LINKS lib)   -> build/bin/NAME
function(evp_add_app name)
  cmake_parse_arguments(A "" "" "SOURCES;LINKS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE evp_warnings ${A_LINKS})
endfunction()

# evp_add_test(NAME SOURCES x_test.cc LINKS lib [LABELS l] [TIMEOUT s])
# A gtest executable registered with ctest. Tests run from the build directory and get
# EVP_SOURCE_DIR / EVP_BIN_DIR / EVP_SHARED_DATA in their environment.
function(evp_add_test name)
  cmake_parse_arguments(A "" "TIMEOUT" "SOURCES;LINKS;LABELS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE evp_warnings GTest::gtest GTest::gtest_main ${A_LINKS})
  add_test(NAME ${name} COMMAND ${name})
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  set(env "EVP_SOURCE_DIR=${CMAKE_SOURCE_DIR};EVP_BIN_DIR=${CMAKE_BINARY_DIR}/bin;EVP_SHARED_DATA=${CMAKE_SOURCE_DIR}/../shared/data")
  if(EVP_SANITIZE)
    # Leaks inside third-party libraries (OpenCV's capture backends probing USB cameras).
    list(APPEND env "LSAN_OPTIONS=suppressions=${CMAKE_SOURCE_DIR}/tools/lsan.supp")
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${A_TIMEOUT} ENVIRONMENT "${env}")
  if(A_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${A_LABELS}")
  endif()
endfunction()
