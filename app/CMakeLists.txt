file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TWINLABEL_BUILD_GUI)
  list(REMOVE_ITEM app_srcs ${CMAKE_CURRENT_SOURCE_DIR}/cmd_gui.cpp)
endif()
add_executable(twinlabel ${app_srcs})
target_link_libraries(twinlabel PRIVATE twinlabel_session CLI11::CLI11)
# `twinlabel train` runs this tree's trainer unless --trainer or $TWINLABEL_TRAINER names another.
target_compile_definitions(twinlabel PRIVATE
  TWINLABEL_TRAINER_DEFAULT="${PROJECT_SOURCE_DIR}/tools/train/train_pose_net.py")
if(TWINLABEL_BUILD_GUI)
  target_link_libraries(twinlabel PRIVATE twinlabel_ui)
  target_compile_definitions(twinlabel PRIVATE TWINLABEL_HAVE_GUI=1)
endif()
