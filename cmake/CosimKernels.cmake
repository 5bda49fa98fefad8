# Helpers for sources that hold host/device kernels: compiled by nvcc when CUDA is on, by g++ else.

# cosim_kernel_sources(file ...): mark sources that call cosim::forall or CUB as CUDA sources.
function(cosim_kernel_sources)
  if(COSIM_HAVE_CUDA)
    set_source_files_properties(${ARGN} PROPERTIES LANGUAGE CUDA)
  endif()
endfunction()

# cosim_target_defaults(target): warnings, OpenMP and CUDA flags shared by every project target.
function(cosim_target_defaults target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic>
    $<$<COMPILE_LANGUAGE:CUDA>:--extended-lambda --expt-relaxed-constexpr -Xcompiler=-Wall,-Wextra,-fopenmp>)
  target_link_libraries(${target} PRIVATE OpenMP::OpenMP_CXX)
  if(COSIM_SANITIZE)
    target_compile_options(${target} PRIVATE
      $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-fsanitize=address,-fsanitize=undefined,-fno-omit-frame-pointer>)
  endif()
endfunction()
