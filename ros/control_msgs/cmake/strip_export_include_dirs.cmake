# Run at install time (see CMakeLists.txt): remove the directories in _drop_dirs from the
# INTERFACE_INCLUDE_DIRECTORIES lists in the installed export file _export_file (relative to the
# install prefix).
set(_path "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/${_export_file}")
if(NOT EXISTS "${_path}")
  message(FATAL_ERROR "strip_export_include_dirs: ${_path} was not installed")
endif()
file(READ "${_path}" _text)
foreach(_dir IN LISTS _drop_dirs)
  if(_dir STREQUAL "")
    continue()
  endif()
  # The directory as the first, a middle, the last or the only item of a quoted list.
  string(REPLACE "\"${_dir};" "\"" _text "${_text}")
  string(REPLACE ";${_dir};" ";" _text "${_text}")
  string(REPLACE ";${_dir}\"" "\"" _text "${_text}")
  string(REPLACE "\"${_dir}\"" "\"\"" _text "${_text}")
endforeach()
file(WRITE "${_path}" "${_text}")
