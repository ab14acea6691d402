# Shared by the build and by the installed demosegConfig.cmake, so consumers find PCL exactly as we do.
# Trap (Debian 12): PCL 1.13's config pulls VTK, whose VTK::mpi target references MPI::MPI_C; without MPI's
# C component found first, CMake's generate step fails. We also ask PCL only for the components we use.
set(DEMOSEG_PCL_COMPONENTS common io kdtree search filters features keypoints registration sample_consensus
    segmentation octree surface)
if(NOT TARGET MPI::MPI_C)
  find_package(MPI QUIET COMPONENTS C)
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PCL 1.12 REQUIRED COMPONENTS ${DEMOSEG_PCL_COMPONENTS})
