# camhead_calib: the rig model (camera models, validation) and the rig importers.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)

add_library(camhead_calib
    src/camera.cpp
    src/rig.cpp
    src/camhead_rig_format.cpp
    src/opencv_importer.cpp
    src/kalibr_importer.cpp
    src/surround360_importer.cpp
    src/yaml_reader.cpp
    src/rig_import.cpp
    src/rig_perturb.cpp
    src/vignetting_fit.cpp
    src/photometric_fit.cpp)
target_include_directories(camhead_calib PUBLIC include PRIVATE src)
target_link_libraries(camhead_calib
    PUBLIC camhead_base Eigen3::Eigen
    PRIVATE nlohmann_json::nlohmann_json yaml-cpp camhead_warnings)
