# Reference FMUs of fmu_switch: RigidContact and CompliantContact, each as
# FMI 2.0 (ME + CS) and FMI 3.0 (ME + CS with event mode / early return),
# all from the same model sources.  Layout as in the Modelica Reference-FMUs:
#
#   include/            FMI headers and fmu_model.h (shared code <-> model)
#   src/                the shared FMI code, buildDescription.xml.in (FMI 3.0)
#   <Model>/            config.h, model.c, FMI2.xml and FMI3.xml (the model
#                       descriptions, packed as modelDescription.xml)
#   test/               call-sequence drivers and fuzzers (sanitizer builds)
#
#   cmake -S fmus -B build/fmus -DCMAKE_BUILD_TYPE=Release
#   cmake --build build/fmus --parallel 2
#
# packs build/fmus/fmi2/<Model>.fmu and build/fmus/fmi3/<Model>.fmu; nothing
# is written outside the build dir.  The explicit step
#
#   cmake --build build/fmus --target copy_fmus      (what `make fmus` runs)
#
# copies them to fmus/<Model>.fmu and fmus/fmi3/<Model>.fmu, the committed
# FMUs that the Python package ships and loads.
# With -DFMUS_SANITIZE=ON (own build dir, e.g. build/fmus-asan) everything is
# compiled with -fsanitize=address,undefined, the FMUs stay in the build dir
# (there is no copy_fmus target), and the scripted call-sequence drivers in
# fmus/test/ are built as well.
cmake_minimum_required(VERSION 3.16)
project(fmu_switch_fmus C)

option(FMUS_SANITIZE "Build with -fsanitize=address,undefined (tests)" OFF)
set(MODELS RigidContact CompliantContact PlanarArm)
# A model whose dynamics are not affine in the state (PlanarArm) brings its
# own Co-Simulation integrator, <Model>/integrator.c, in place of src/flow.c
# and its matrix exponential (src/expm.c), on include/dopri5.h,
# include/dopri5_step.h and include/contact_locate.h.  Every model here has one contact
# relation: its event hooks are src/contact_events.c.
function(model_sources MODEL OUT)
  set(MDIR ${CMAKE_CURRENT_SOURCE_DIR}/${MODEL})
  set(CORE ${CMAKE_CURRENT_SOURCE_DIR}/src/fmu_core.c ${CMAKE_CURRENT_SOURCE_DIR}/src/contact_events.c)
  if (EXISTS ${MDIR}/integrator.c)
    set(${OUT} ${CORE} ${MDIR}/integrator.c PARENT_SCOPE)
  else ()
    set(${OUT} ${CORE} ${CMAKE_CURRENT_SOURCE_DIR}/src/flow.c ${CMAKE_CURRENT_SOURCE_DIR}/src/expm.c PARENT_SCOPE)
  endif ()
endfunction()
set(FMI_VERSIONS 2)
if (EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/fmi3Functions.c)
  list(APPEND FMI_VERSIONS 3)
endif ()

if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif ()
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)

if (MSVC)
  set(WARN /W4)
else ()
  set(WARN -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter)
endif ()
if (FMUS_SANITIZE)
  set(SAN -fsanitize=address,undefined -fno-omit-frame-pointer
          -fno-sanitize-recover=all -g -O1)
endif ()

# FMI platform folder names
if (WIN32)
  set(PLAT2 win64)
  set(PLAT3 x86_64-windows)
elseif (APPLE)
  set(PLAT2 darwin64)
  set(PLAT3 x86_64-darwin)
else ()
  set(PLAT2 linux64)
  set(PLAT3 x86_64-linux)
endif ()

set(INC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set(SRC ${CMAKE_CURRENT_SOURCE_DIR}/src)
set(HEADERS2 ${INC}/fmi2Functions.h ${INC}/fmi2FunctionTypes.h
             ${INC}/fmi2TypesPlatform.h ${INC}/fmu_model.h ${INC}/dense.h ${INC}/dopri5.h)
set(HEADERS3 ${INC}/fmi3Functions.h ${INC}/fmi3FunctionTypes.h
             ${INC}/fmi3PlatformTypes.h ${INC}/fmu_model.h ${INC}/dense.h ${INC}/dopri5.h)
# and the step and the contact locator of the models with their own integrator (PlanarArm)
set(HEADERS_INTEGRATOR ${INC}/dopri5_step.h ${INC}/contact_locate.h)

set(PACKED_FMUS)      # pairs: packed FMU in the build dir, its committed copy
foreach (MODEL ${MODELS})
  set(MDIR ${CMAKE_CURRENT_SOURCE_DIR}/${MODEL})
  foreach (V ${FMI_VERSIONS})
    set(T ${MODEL}_fmi${V})
    set(STAGE ${CMAKE_CURRENT_BINARY_DIR}/fmu${V}/${MODEL})
    set(XML ${MDIR}/FMI${V}.xml)
    set(OUT_FMU ${CMAKE_CURRENT_BINARY_DIR}/fmi${V}/${MODEL}.fmu)
    if (V EQUAL 2)
      set(PLAT ${PLAT2})
      set(HEADERS ${HEADERS2})
      set(COPY_TO ${CMAKE_CURRENT_SOURCE_DIR}/${MODEL}.fmu)
    else ()
      set(PLAT ${PLAT3})
      set(HEADERS ${HEADERS3})
      set(COPY_TO ${CMAKE_CURRENT_SOURCE_DIR}/fmi3/${MODEL}.fmu)
    endif ()
    if (EXISTS ${MDIR}/integrator.c)
      list(APPEND HEADERS ${HEADERS_INTEGRATOR})
    endif ()
    list(APPEND PACKED_FMUS ${OUT_FMU} ${COPY_TO})
    model_sources(${MODEL} CORE_SOURCES)
    set(SOURCES ${CORE_SOURCES} ${SRC}/fmi${V}Functions.c ${MDIR}/model.c)

    add_library(${T} SHARED ${SOURCES})
    target_include_directories(${T} PRIVATE ${MDIR} ${INC})
    target_compile_options(${T} PRIVATE ${WARN} ${SAN})
    target_link_options(${T} PRIVATE ${SAN})
    if (NOT WIN32)
      target_link_libraries(${T} PRIVATE m)
    endif ()
    set_target_properties(${T} PROPERTIES OUTPUT_NAME ${MODEL} PREFIX ""
      C_VISIBILITY_PRESET hidden
      LIBRARY_OUTPUT_DIRECTORY ${STAGE}/binaries/${PLAT}
      RUNTIME_OUTPUT_DIRECTORY ${STAGE}/binaries/${PLAT})

    # FMU layout: modelDescription.xml (from FMI<V>.xml), binaries/<platform>/,
    # sources/ (flat, so that `fmpy compile` rebuilds it with sources/ as
    # include directory).  Re-packed when the binary, the XML or a source
    # changes.
    set(COPY_SOURCES ${SOURCES} ${HEADERS} ${MDIR}/config.h)
    set(EXTRA_DEPS)
    if (V EQUAL 3)
      set(CORE_SOURCE_FILES "")
      foreach (F ${CORE_SOURCES})
        get_filename_component(N ${F} NAME)
        string(APPEND CORE_SOURCE_FILES "      <SourceFile name=\"${N}\"/>\n")
      endforeach ()
      configure_file(${SRC}/buildDescription.xml.in
                     ${STAGE}/sources/buildDescription.xml @ONLY)
      list(APPEND EXTRA_DEPS ${STAGE}/sources/buildDescription.xml)
    endif ()
    file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fmi${V})
    add_custom_command(OUTPUT ${OUT_FMU}
      COMMAND ${CMAKE_COMMAND} -E copy ${XML} ${STAGE}/modelDescription.xml
      COMMAND ${CMAKE_COMMAND} -E make_directory ${STAGE}/sources
      COMMAND ${CMAKE_COMMAND} -E copy ${COPY_SOURCES} ${STAGE}/sources/
      COMMAND ${CMAKE_COMMAND} -E tar cf ${OUT_FMU} --format=zip
              "--mtime=2024-01-01 00:00:00 UTC" modelDescription.xml binaries sources
      DEPENDS ${T} ${XML} ${COPY_SOURCES} ${EXTRA_DEPS}
      WORKING_DIRECTORY ${STAGE}
      COMMENT "Packing ${OUT_FMU}"
      VERBATIM)
    add_custom_target(${T}_fmu ALL DEPENDS ${OUT_FMU})
  endforeach ()
endforeach ()

if (NOT FMUS_SANITIZE)
  # the explicit step that updates the committed FMUs (package data) from the
  # build dir; never part of `all`, never in a sanitizer build
  set(COPY_COMMANDS)
  set(COPY_DEPENDS)
  while (PACKED_FMUS)
    list(POP_FRONT PACKED_FMUS FROM TO)
    list(APPEND COPY_COMMANDS COMMAND ${CMAKE_COMMAND} -E copy_if_different ${FROM} ${TO})
    list(APPEND COPY_DEPENDS ${FROM})
  endwhile ()
  add_custom_target(copy_fmus ${COPY_COMMANDS}
    DEPENDS ${COPY_DEPENDS}
    COMMENT "Copying the packed FMUs to fmus/<Model>.fmu and fmus/fmi3/<Model>.fmu"
    VERBATIM)
  foreach (MODEL ${MODELS})
    foreach (V ${FMI_VERSIONS})
      add_dependencies(copy_fmus ${MODEL}_fmi${V}_fmu)
    endforeach ()
  endforeach ()
endif ()

if (FMUS_SANITIZE)
  # scripted call sequences against every API entry point, under ASan/UBSan
  foreach (MODEL ${MODELS})
    foreach (V ${FMI_VERSIONS})
      set(T driver_${MODEL}_fmi${V})
      set(MDIR ${CMAKE_CURRENT_SOURCE_DIR}/${MODEL})
      model_sources(${MODEL} CORE_SOURCES)
      add_executable(${T} ${CMAKE_CURRENT_SOURCE_DIR}/test/driver_fmi${V}.c
                     ${CORE_SOURCES} ${SRC}/fmi${V}Functions.c ${MDIR}/model.c)
      target_include_directories(${T} PRIVATE ${MDIR} ${INC})
      target_compile_options(${T} PRIVATE ${WARN} ${SAN})
      target_link_options(${T} PRIVATE ${SAN})
      target_link_libraries(${T} PRIVATE m)
    endforeach ()
  endforeach ()
endif ()
