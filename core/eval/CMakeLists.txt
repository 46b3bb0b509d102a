# core/eval: Ground segmentation and texture evaluation against a ground truth.
terrascope_add_part(eval
  SOURCES
    ground_eval.cpp
    odometry_eval.cpp
    texture_eval.cpp)
