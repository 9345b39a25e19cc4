# Generates C++ headers (evp_lcmtypes) and a Java jar (build/lib/evp_lcmtypes.jar) from the
# .lcm files, and puts evp-spy (lcm-spy with our types) in build/bin.
file(GLOB EVP_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/evp/*.lcm)
file(GLOB PROCMAN_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/procman/*.lcm)
set(ALL_LCM_FILES ${EVP_LCM_FILES} ${PROCMAN_LCM_FILES})

set(GEN_DIR ${CMAKE_BINARY_DIR}/lcmtypes)
set(CPP_OUT)
foreach(f ${EVP_LCM_FILES})
  get_filename_component(n ${f} NAME_WE)
  list(APPEND CPP_OUT ${GEN_DIR}/include/evp/${n}.hpp)
endforeach()
foreach(f ${PROCMAN_LCM_FILES})
  get_filename_component(n ${f} NAME_WE)
  list(APPEND CPP_OUT ${GEN_DIR}/include/procman_lcm/${n}.hpp)
endforeach()

add_custom_command(
  OUTPUT ${CPP_OUT}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}/include
  COMMAND ${LCM_GEN} --cpp --cpp-std c++11 --cpp-hpath ${GEN_DIR}/include ${ALL_LCM_FILES}
  DEPENDS ${ALL_LCM_FILES}
  COMMENT "lcm-gen: C++ headers")
add_custom_target(evp_lcmtypes_cpp ALL DEPENDS ${CPP_OUT})

add_library(evp_lcmtypes INTERFACE)
add_dependencies(evp_lcmtypes evp_lcmtypes_cpp)
target_include_directories(evp_lcmtypes SYSTEM INTERFACE ${GEN_DIR}/include)
target_link_libraries(evp_lcmtypes INTERFACE PkgConfig::LCM)

if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE)
  set(JAR ${CMAKE_BINARY_DIR}/lib/evp_lcmtypes.jar)
  set(JAVA_SOURCES)
  foreach(f ${EVP_LCM_FILES})
    get_filename_component(n ${f} NAME_WE)
    list(APPEND JAVA_SOURCES ${GEN_DIR}/java/evp/${n}.java)
  endforeach()
  foreach(f ${PROCMAN_LCM_FILES})
    get_filename_component(n ${f} NAME_WE)
    list(APPEND JAVA_SOURCES ${GEN_DIR}/java/procman_lcm/${n}.java)
  endforeach()
  add_custom_command(
    OUTPUT ${JAR}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${GEN_DIR}/java ${GEN_DIR}/classes
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}/java
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}/classes
    COMMAND ${LCM_GEN} -j --jpath ${GEN_DIR}/java ${ALL_LCM_FILES}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp /usr/share/java/lcm.jar -d ${GEN_DIR}/classes ${JAVA_SOURCES}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${JAR} -C ${GEN_DIR}/classes .
    DEPENDS ${ALL_LCM_FILES}
    COMMENT "lcm-gen: Java jar")
  add_custom_target(evp_lcmtypes_jar ALL DEPENDS ${JAR})
  configure_file(${CMAKE_SOURCE_DIR}/tools/evp-spy.in ${CMAKE_BINARY_DIR}/bin/evp-spy
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE
    @ONLY)
else()
  message(WARNING "No Java compiler: evp_lcmtypes.jar and evp-spy are not built")
endif()
