camhead_add_test(test_calib
    SOURCES test_camera_models.cpp test_rig_validation.cpp test_importers.cpp test_rig_perturb.cpp
    LIBS camhead_calib nlohmann_json::nlohmann_json)
