# libFuzzer targets (clang only): configure a separate build with
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DTWINLABEL_FUZZ=ON -DTWINLABEL_BUILD_GUI=OFF
# and run scripts/fuzz.sh. The libraries are instrumented with -fsanitize=fuzzer-no-link,address,undefined.
foreach(target fuzz_mesh fuzz_calibration fuzz_pose_track fuzz_twin_json fuzz_project_open)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE twinlabel_labelling)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
