# The ROS 2 Jazzy wheels on PyPI export their Python bindings' targets (<pkg>__rosidl_generator_py)
# with the include directories of the host that built the wheels
# (/opt/python/cp311-cp311/include/python3.11 and that host's numpy headers), which do not exist
# here, and CMake refuses to generate a target linking them. The bindings built here get this
# machine's Python and numpy headers from rosidl_generator_py's own find_package(Python3), so the
# missing directories are dropped. A ROS 2 install whose directories exist is left as it is.
#
# Call drop_missing_include_dirs() after rosidl_generate_interfaces(), which imports those targets.
function(drop_missing_include_dirs)
  get_property(imported DIRECTORY PROPERTY IMPORTED_TARGETS)
  foreach(target IN LISTS imported)
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT dirs)
      continue()
    endif()
    set(kept "")
    foreach(dir IN LISTS dirs)
      if(dir MATCHES "^\\$<" OR EXISTS "${dir}")   # generator expressions are kept as they are
        list(APPEND kept "${dir}")
      else()
        message(STATUS "${target}: dropped the missing include directory ${dir}")
      endif()
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${kept}")
  endforeach()
endfunction()
