# Seeds a corpus directory from the shared glTF folders (skipped when absent), then runs the
# fuzzer for SECONDS seconds. A crash, leak, timeout or RSS overrun makes the test fail.
file(MAKE_DIRECTORY "${CORPUS}")
foreach(folder scenes bad-gltf)
  if(IS_DIRECTORY "${SHARED}/${folder}")
    file(GLOB_RECURSE seeds "${SHARED}/${folder}/*.gltf" "${SHARED}/${folder}/*.glb")
    foreach(seed ${seeds})
      file(SIZE "${seed}" seed_size)
      if(seed_size LESS_EQUAL 4194304)
        string(MD5 seed_name "${seed}")
        get_filename_component(ext "${seed}" EXT)
        configure_file("${seed}" "${CORPUS}/seed_${seed_name}${ext}" COPYONLY)
      endif()
    endforeach()
  else()
    message(STATUS "no ${SHARED}/${folder}: fuzzing without those seeds")
  endif()
endforeach()
execute_process(
  COMMAND "${FUZZER}" -max_total_time=${SECONDS} -rss_limit_mb=2048 -timeout=10 -max_len=4194304
          -print_final_stats=1 "${CORPUS}"
  RESULT_VARIABLE result)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "${FUZZER} failed (exit ${result}); the crashing input is in the working directory")
endif()
