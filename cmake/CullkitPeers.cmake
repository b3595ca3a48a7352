# Peers: other people's rasterizers that the benchmarks measure against in the same run
# (docs/peers.md). They are built from the shared data folder at configure time, never copied
# into this repository, never installed or exported, and compiled without our warning flags
# (not our code: -Werror must not apply to it). Included from bench/CMakeLists.txt only.
#
# CULLKIT_DATA: the shared data folder (CMake variable, else the CULLKIT_DATA environment
# variable, else ../shared next to the repository), as the tests and benchmarks find it at run
# time.
if(NOT DEFINED CULLKIT_DATA)
  if(DEFINED ENV{CULLKIT_DATA} AND NOT "$ENV{CULLKIT_DATA}" STREQUAL "")
    set(CULLKIT_DATA "$ENV{CULLKIT_DATA}")
  else()
    set(CULLKIT_DATA "${PROJECT_SOURCE_DIR}/../shared")
  endif()
endif()

# Intel's Masked Occlusion Culling (Apache-2.0), see ${CULLKIT_DATA}/peers/README.md.
set(CULLKIT_PEER_MOC_DIR "${CULLKIT_DATA}/peers/MaskedOcclusionCulling")
if(EXISTS "${CULLKIT_PEER_MOC_DIR}/MaskedOcclusionCulling.h")
  set(moc_main "${CULLKIT_PEER_MOC_DIR}/MaskedOcclusionCulling.cpp")
  set(moc_avx2 "${CULLKIT_PEER_MOC_DIR}/MaskedOcclusionCullingAVX2.cpp")
  set(moc_avx512 "${CULLKIT_PEER_MOC_DIR}/MaskedOcclusionCullingAVX512.cpp")
  add_library(cullkit_peer_moc STATIC EXCLUDE_FROM_ALL ${moc_main} ${moc_avx2} ${moc_avx512})
  # The flags upstream's CMakeLists uses, per file: the dispatcher and SSE paths at SSE4.1, the
  # AVX2 and AVX-512 paths in their own files; Create() picks one at run time.
  set_source_files_properties(${moc_main} PROPERTIES COMPILE_OPTIONS "-msse4.1;-DUSE_AVX512=1")
  set_source_files_properties(${moc_avx2} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mbmi;-mbmi2;-mlzcnt")
  set_source_files_properties(${moc_avx512} PROPERTIES COMPILE_OPTIONS
    "-mavx2;-mfma;-mbmi;-mbmi2;-mlzcnt;-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-DUSE_AVX512=1")
  target_compile_options(cullkit_peer_moc PRIVATE -w)
  # SYSTEM: our benchmark includes its header under -Werror.
  target_include_directories(cullkit_peer_moc SYSTEM INTERFACE "${CULLKIT_PEER_MOC_DIR}")
  message(STATUS "cullkit: Masked Occlusion Culling peer found at ${CULLKIT_PEER_MOC_DIR}")
else()
  message(STATUS "cullkit: Masked Occlusion Culling peer not found at ${CULLKIT_PEER_MOC_DIR} "
                 "(set CULLKIT_DATA): the Moc benchmarks will be skipped")
endif()
