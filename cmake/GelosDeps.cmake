# Third-party dependencies. Each missing one stops configuration with the
# Debian package that provides it; scripts/setup installs them all.
find_package(PkgConfig QUIET)

function(gelos_missing what pkg)
  message(FATAL_ERROR
    "gelos: ${what} not found. On Debian 12 install it with:\n"
    "    sudo apt-get install ${pkg}\n"
    "or run scripts/setup, which installs every build dependency.")
endfunction()

if(NOT PkgConfig_FOUND)
  gelos_missing("pkg-config" "pkg-config")
endif()

# LAPACKE + CBLAS from OpenBLAS.
find_path(GELOS_LAPACKE_INCLUDE lapacke.h)
find_library(GELOS_LAPACKE_LIB lapacke)
find_path(GELOS_CBLAS_INCLUDE cblas.h PATH_SUFFIXES openblas x86_64-linux-gnu x86_64-linux-gnu/openblas-pthread)
find_library(GELOS_OPENBLAS_LIB openblas)
if(NOT GELOS_LAPACKE_INCLUDE OR NOT GELOS_LAPACKE_LIB)
  gelos_missing("LAPACKE" "liblapacke-dev")
endif()
if(NOT GELOS_CBLAS_INCLUDE OR NOT GELOS_OPENBLAS_LIB)
  gelos_missing("OpenBLAS (CBLAS)" "libopenblas-dev")
endif()
add_library(gelos_dep_lapack INTERFACE)
target_include_directories(gelos_dep_lapack INTERFACE ${GELOS_LAPACKE_INCLUDE} ${GELOS_CBLAS_INCLUDE})
target_link_libraries(gelos_dep_lapack INTERFACE ${GELOS_LAPACKE_LIB} ${GELOS_OPENBLAS_LIB} m)

# FLANN: Debian's flann.pc requires hdf5.pc, which libflann-dev does not
# pull in, so the C library is located directly.
find_path(GELOS_FLANN_INCLUDE flann/flann.h)
find_library(GELOS_FLANN_LIB flann)
if(NOT GELOS_FLANN_INCLUDE OR NOT GELOS_FLANN_LIB)
  gelos_missing("FLANN" "libflann-dev")
endif()
add_library(gelos_dep_flann INTERFACE)
target_include_directories(gelos_dep_flann INTERFACE ${GELOS_FLANN_INCLUDE})
target_link_libraries(gelos_dep_flann INTERFACE ${GELOS_FLANN_LIB})

find_package(Ceres QUIET)
if(NOT Ceres_FOUND)
  gelos_missing("Ceres Solver" "libceres-dev")
endif()

find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio)
if(NOT OpenCV_FOUND)
  gelos_missing("OpenCV (core, imgproc, imgcodecs, videoio)" "libopencv-dev")
endif()

pkg_check_modules(MODBUS QUIET IMPORTED_TARGET libmodbus)
if(NOT MODBUS_FOUND)
  gelos_missing("libmodbus" "libmodbus-dev")
endif()

find_package(Threads REQUIRED)
