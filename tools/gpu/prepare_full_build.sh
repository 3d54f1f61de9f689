#!/usr/bin/env bash
# Prepares .device/ (ignored) for tools/gpu/full_check.sh: everything tools/gpu/prepare_solver_check.sh
# puts there, plus a minimal OpenCV built here from Debian's own opencv source package (core,
# imgproc, imgcodecs with PNG and JPEG only, calib3d, features2d, flann, video; about 10 MB as
# shared libraries instead of the 190 MB that Debian's imgcodecs pulls in through GDAL), the shared
# libraries it and yaml-cpp need that the GPU image may lack, and the header-only Eigen and
# nlohmann-json. It all travels as one xz archive (.device/full_deps.tar.xz) that full_check.sh
# unpacks there. Takes about 30 minutes on 2 cores the first time; later runs reuse the build.
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$PWD
bash tools/gpu/prepare_solver_check.sh
sudo_if_needed() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }
command -v dpkg-source >/dev/null || sudo_if_needed apt-get install -y --no-install-recommends dpkg-dev

work=${SFVO_OPENCV_WORK:-$repo/.device-work}
prefix=$work/stage
mkdir -p "$work"
# Debian's source of the very OpenCV the CPU build uses, fetched through a private source list so
# the machine's own apt configuration stays untouched.
if [ ! -d "$work/src" ]; then
  mkdir -p "$work/apt/lists/partial" "$work/fetch"
  echo "deb-src http://deb.debian.org/debian bookworm main" >"$work/apt/sources.list"
  apt_opts=(-o Dir::Etc::SourceList="$work/apt/sources.list" -o Dir::Etc::SourceParts=/dev/null
            -o Dir::State::Lists="$work/apt/lists")
  apt-get "${apt_opts[@]}" update
  (cd "$work/fetch" && apt-get "${apt_opts[@]}" source opencv)
  mv "$work"/fetch/opencv-*/ "$work/src"
fi

# The GPU hosts are x86-64 server CPUs with AVX2; one baseline and no run-time dispatch keeps the
# build and the libraries small. The Debian source has no bundled 3rdparty folder, so PNG, JPEG and
# zlib come from this machine's Debian libraries (their shared objects travel too).
if [ ! -f "$prefix/lib/libopencv_core.so" ]; then
  cmake -S "$work/src" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_INSTALL_PREFIX="$prefix" -DBUILD_SHARED_LIBS=ON \
    -DBUILD_LIST=core,imgproc,imgcodecs,calib3d,features2d,flann,video \
    -DCPU_BASELINE=AVX2 -DCPU_DISPATCH= \
    -DWITH_PNG=ON -DWITH_JPEG=ON -DWITH_TIFF=OFF -DWITH_WEBP=OFF -DWITH_OPENJPEG=OFF \
    -DWITH_JASPER=OFF -DWITH_OPENEXR=OFF -DWITH_GDAL=OFF -DWITH_GDCM=OFF -DWITH_IMGCODEC_HDR=OFF \
    -DWITH_IMGCODEC_SUNRASTER=OFF -DWITH_IMGCODEC_PXM=OFF -DWITH_IMGCODEC_PFM=OFF \
    -DWITH_TBB=OFF -DWITH_OPENMP=OFF -DWITH_IPP=OFF -DWITH_ITT=OFF -DWITH_LAPACK=OFF \
    -DWITH_EIGEN=OFF -DWITH_OPENCL=OFF -DWITH_VA=OFF -DWITH_VA_INTEL=OFF -DWITH_GTK=OFF \
    -DWITH_QT=OFF -DWITH_FFMPEG=OFF -DWITH_GSTREAMER=OFF -DWITH_V4L=OFF -DWITH_1394=OFF \
    -DWITH_PROTOBUF=OFF -DWITH_QUIRC=OFF -DWITH_ADE=OFF -DWITH_CUDA=OFF -DWITH_VTK=OFF \
    -DWITH_OPENVX=OFF -DWITH_CAROTENE=OFF -DWITH_LIBREALSENSE=OFF -DWITH_ONNX=OFF \
    -DBUILD_TESTS=OFF -DBUILD_PERF_TESTS=OFF -DBUILD_EXAMPLES=OFF -DBUILD_opencv_apps=OFF \
    -DBUILD_JAVA=OFF -DBUILD_opencv_python3=OFF -DBUILD_DOCS=OFF -DINSTALL_C_EXAMPLES=OFF \
    -DOPENCV_GENERATE_PKGCONFIG=OFF -DCMAKE_INSTALL_RPATH='$ORIGIN' >"$work/configure.log"
  cmake --build "$work/build" -j "$(nproc)"
  cmake --install "$work/build" >/dev/null
  strip --strip-unneeded "$prefix"/lib/libopencv_*.so.*.*
fi

# The non-Debian image there may lack these; $ORIGIN in OpenCV's run path finds them beside it.
lib=/usr/lib/x86_64-linux-gnu
cp -L "$lib/libpng16.so.16" "$lib/libjpeg.so.62" "$lib/libyaml-cpp.so.0.7" "$prefix/lib/"
mkdir -p "$prefix/include" "$prefix/lib/cmake" "$prefix/share/cmake" "$prefix/share/eigen3"
cp -r /usr/include/eigen3 /usr/include/nlohmann /usr/include/yaml-cpp "$prefix/include/"
cp -r /usr/share/eigen3/cmake "$prefix/share/eigen3/"
cp -r /usr/share/cmake/nlohmann_json "$prefix/share/cmake/"
# yaml-cpp's CMake package names Debian's absolute paths; a relocatable copy points at the stage.
mkdir -p "$prefix/lib/cmake/yaml-cpp"
cat >"$prefix/lib/cmake/yaml-cpp/yaml-cpp-config.cmake" <<'EOF'
get_filename_component(_yaml_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
if(NOT TARGET yaml-cpp)
  add_library(yaml-cpp SHARED IMPORTED)
  set_target_properties(yaml-cpp PROPERTIES
    IMPORTED_LOCATION "${_yaml_prefix}/lib/libyaml-cpp.so.0.7"
    INTERFACE_INCLUDE_DIRECTORIES "${_yaml_prefix}/include")
endif()
set(YAML_CPP_LIBRARIES yaml-cpp)
set(yaml-cpp_FOUND TRUE)
EOF
echo 'set(PACKAGE_VERSION 0.7.0)
set(PACKAGE_VERSION_COMPATIBLE TRUE)' >"$prefix/lib/cmake/yaml-cpp/yaml-cpp-config-version.cmake"

# The textures and trajectories the full test suite reads (the UniMatch fixtures are already there).
cp -r ../shared/textures .device/shared/
rm -rf .device/shared/fixtures/trajectories
cp -r ../shared/fixtures/trajectories .device/shared/fixtures/
tar -C "$prefix" -cJf .device/full_deps.tar.xz .
du -sh .device/full_deps.tar.xz .device
