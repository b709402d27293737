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

# camhead_rig_calibration: geometric rig calibration from the head's own frames (issue #20 item 3):
# overlap pairs, feature matching, the bundle adjustment (Eigen). Host-side only: camhead-calib and
# the tests link it, the firmware does not. The feature detector is OpenCV's SIFT (features2d, Debian
# libopencv-dev); it is optional: without it (the aarch64 cross build) matchFeatures reports that
# this build has no feature matching, and the adjustment still builds.
find_package(OpenCV QUIET COMPONENTS core features2d)
add_library(camhead_rig_calibration src/rig_calibration.cpp src/rig_features.cpp src/target_calibration.cpp)
target_include_directories(camhead_rig_calibration PUBLIC include)
target_link_libraries(camhead_rig_calibration PUBLIC camhead_calib PRIVATE camhead_warnings)
if(OpenCV_FOUND)
    target_compile_definitions(camhead_rig_calibration PRIVATE CAMHEAD_HAVE_OPENCV=1)
    target_include_directories(camhead_rig_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(camhead_rig_calibration PRIVATE opencv_core opencv_features2d)
endif()
# Intrinsics from a chessboard (target_calibration.cpp): OpenCV calib3d's corner detector and
# calibrateCamera / fisheye::calibrate, the reference implementations of Zhang's method — same
# package, same optionality.
find_package(OpenCV QUIET COMPONENTS core imgproc calib3d)
if(OpenCV_FOUND)
    target_compile_definitions(camhead_rig_calibration PRIVATE CAMHEAD_HAVE_OPENCV_CALIB3D=1)
    target_include_directories(camhead_rig_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_link_libraries(camhead_rig_calibration PRIVATE opencv_core opencv_imgproc opencv_calib3d)
endif()
