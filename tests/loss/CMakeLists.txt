sfvo_add_test(test_loss
  SOURCES
    test_image_ops.cpp
    test_pose_loss.cpp
    test_confidence_loss.cpp
    test_correspondence_loss.cpp
    test_flow_supervision.cpp
  DEPS sfvo::loss)
