twinlabel_library(twinlabel_core
  PUBLIC Eigen3::Eigen Threads::Threads spdlog::spdlog nlohmann_json::nlohmann_json)
