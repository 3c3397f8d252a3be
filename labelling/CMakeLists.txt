twinlabel_library(twinlabel_labelling
  PUBLIC twinlabel_tracking SQLite::SQLite3)
