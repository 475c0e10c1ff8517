# ctest -P script: the installed shared libraries export their API and nothing else. Every
# defined dynamic symbol of LIBSLF (libslf.so), demangled, is a slf_* C function or in the slf::
# C++ public API (not in an internal namespace: slf::detail, slf::container, slf::advanced,
# slf::validator, nor a member of a hidden Impl); every one of LIBVALIDATE (libslf_validate.so)
# is a slf_validate_* C function. A few names each must be there, so that an empty list fails.
# Arguments: NM, LIBSLF, LIBVALIDATE.
function(exported_symbols lib out)
  execute_process(COMMAND ${NM} -D --defined-only -C ${lib} OUTPUT_VARIABLE text RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${NM} -D --defined-only -C ${lib} failed")
  endif()
  string(REPLACE ";" "\\;" text "${text}")
  string(REPLACE "\n" ";" lines "${text}")
  set(names "")
  foreach(line IN LISTS lines)
    # "0000000000012345 T name": address, type letter, name (which may hold spaces).
    if(line MATCHES "^[0-9a-fA-F]* *[A-Za-z] (.+)$")
      list(APPEND names "${CMAKE_MATCH_1}")
    endif()
  endforeach()
  set(${out} "${names}" PARENT_SCOPE)
endfunction()

function(check lib allowed forbidden required)
  exported_symbols(${lib} names)
  list(LENGTH names count)
  set(bad "")
  foreach(name IN LISTS names)
    if(NOT name MATCHES "${allowed}" OR (NOT forbidden STREQUAL "" AND name MATCHES "${forbidden}"))
      string(APPEND bad "\n  ${name}")
    endif()
  endforeach()
  if(NOT bad STREQUAL "")
    message(FATAL_ERROR "${lib} exports symbols outside its API:${bad}")
  endif()
  foreach(want IN LISTS required)
    list(FIND names "${want}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${lib} does not export ${want}")
    endif()
  endforeach()
  message(STATUS "${lib}: ${count} exported symbols, all in its API")
endfunction()

check(${LIBSLF} "^(slf_[a-z_]+|slf::[A-Za-z].*)$"
      "^slf::(detail|container|advanced|validator|codec)::|::Impl::|^slf::[A-Za-z_:]*Impl\\("
      "slf_open;slf_close;slf_lookup;slf::Field::~Field();slf::Status::to_string[abi:cxx11]() const")
check(${LIBVALIDATE} "^slf_validate_[a-z_]+$" "" "slf_validate_json;slf_validate_free")
