# twinlabel_library(NAME DEPS...) makes one static library from every .cpp in the calling folder
# (recursively), so adding a file never needs a CMake edit. Headers are included as "folder/file.h".
function(twinlabel_library name)
  cmake_parse_arguments(ARG "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(NOT srcs)  # a layer with headers only so far
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARG_PUBLIC})
    return()
  endif()
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
endfunction()

# twinlabel_test(NAME DIR DEPS...) makes one gtest executable from every *_test.cpp in tests/DIR.
function(twinlabel_test name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    TWINLABEL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TWINLABEL_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    TWINLABEL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # The video index cache of test videos goes to the build folder, not the user's cache folder.
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600
                       ENVIRONMENT "TWINLABEL_CACHE_DIR=${PROJECT_BINARY_DIR}/test-cache")
endfunction()
