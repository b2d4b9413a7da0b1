find_package(doctest REQUIRED)
include(doctest)

# One test executable per concern: tests/<concern>/test_*.cpp.
add_library(lpm_test_main OBJECT test_main.cpp)
target_link_libraries(lpm_test_main PRIVATE doctest::doctest lpm lpm_warnings)

file(GLOB LPM_TEST_CONCERNS LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(concern IN LISTS LPM_TEST_CONCERNS)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${concern})
    file(GLOB concern_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${concern}/test_*.cpp)
    if(concern_sources)
      set(target test_${concern})
      add_executable(${target} ${concern_sources} $<TARGET_OBJECTS:lpm_test_main>)
      target_link_libraries(${target} PRIVATE lpm doctest::doctest lpm_warnings)
      target_compile_definitions(${target} PRIVATE
        LPM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LPM_BINARY="$<TARGET_FILE:lpm-dr>")
      add_dependencies(${target} lpm-dr)
      doctest_discover_tests(${target} TEST_PREFIX "${concern}/" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                             ADD_LABELS 1 PROPERTIES LABELS "${concern}")
    endif()
  endif()
endforeach()

# The failure suite with each explicitly chosen method (its scenes use the default, auto, in the
# runs above): long, not in CI (tools/test-long runs them).
set(LPM_LONG_TEST_METHODS adr newton-pcg newton-factor)
if(LPM_WITH_HYPRE)
  list(APPEND LPM_LONG_TEST_METHODS newton-amg)
endif()
foreach(method IN LISTS LPM_LONG_TEST_METHODS)
  add_test(NAME failure-with-${method} COMMAND test_failure)
  set_tests_properties(failure-with-${method} PROPERTIES ENVIRONMENT "LPM_TEST_SOLVER=${method}"
                       LABELS "long" TIMEOUT 3600)
endforeach()

# A clone must stand alone: no file cites the model or contract documents kept outside the
# repository (the project's own are docs/theory.md and docs/cli.md).
# Includes point down the layer order of docs/architecture.md (known upward edges listed there).
add_test(NAME layers/includes-point-down
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME docs/self-contained
         COMMAND sh -c "! grep -rlE 'THEORY[.]md|SPEC[.]md|[.][.]/shared' --exclude=CMakeLists.txt src include tests tools bench docs configs README.md"
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# tools/count_cracks.py on synthetic damage fields, and the Hashin-field references of the
# transverse-cracking validation (tools/validation/crack_progression.py); numpy only, ~10 s.
add_test(NAME tools/count-cracks
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/tools/test_count_cracks.py)
