sfvo_add_library(sfvo_loss
  SOURCES
    loss_terms.cpp
    masked_mean.cpp
    ssim.cpp
    warp.cpp
    pose_loss.cpp
    confidence_loss.cpp
    correspondence_loss.cpp
    sfvo_loss.cpp
    flow_supervision.cpp
  DEPS sfvo::geometry sfvo::core)
add_library(sfvo::loss ALIAS sfvo_loss)
