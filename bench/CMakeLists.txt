# One executable per bench_*.cpp; each prints ratios against a reference measured in the same run.
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE twinlabel_labelling)
  target_compile_definitions(${name} PRIVATE TWINLABEL_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")  # helper scripts
  if(name STREQUAL "bench_video")
    target_link_libraries(${name} PRIVATE opencv_videoio)  # OpenCV seeking is the reference, in this bench only
  endif()
  if(TWINLABEL_BUILD_GUI AND name MATCHES "^bench_ui")
    target_link_libraries(${name} PRIVATE twinlabel_ui)
  endif()
endforeach()
