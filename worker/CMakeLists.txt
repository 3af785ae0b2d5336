# The engine: mesh input and subdivision, patch hierarchy, token relaxation, point hierarchy.
# Hot loops run on flat arrays; OpenMesh is used for input only.
add_library(stipple_engine
  mesh/surface_mesh.cpp
  hierarchy/centroidal.cpp
  hierarchy/coverage.cpp
  hierarchy/parallel.cpp
  hierarchy/patch_fusion.cpp
  hierarchy/patch_fusion_rounds.cpp
  hierarchy/point_hierarchy.cpp
  hierarchy/point_mapping.cpp
  hierarchy/point_release.cpp
  hierarchy/point_placement.cpp
  hierarchy/point_radii.cpp
  hierarchy/polish.cpp
  # Finer levels on demand (issue 13, deep zoom).
  hierarchy/refinement.cpp
  hierarchy/refinement_cells.cpp
  hierarchy/refinement_blocks.cpp
  hierarchy/spacing.cpp
  hierarchy/spatial_hash.cpp
  hierarchy/surface_walk.cpp
  hierarchy/token_relaxation.cpp
  hierarchy/visibility.cpp
  mesh/mesh_importer.cpp
  mesh/mesh_loader.cpp
  mesh/mesh_prescan.cpp
  mesh/off_prescan.cpp
  mesh/ply_mesh_reader.cpp
  mesh/subdivision.cpp
  # Colour and texture input (issue 11).
  mesh/asset_path.cpp
  mesh/mesh_archive.cpp
  mesh/obj_appearance.cpp
  mesh/surface_colour.cpp
  mesh/texture_image.cpp
)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)  # its CMake config needs libzip-tools
target_include_directories(stipple_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_engine PUBLIC stipple_proto Threads::Threads
                      PRIVATE OpenMeshCore PNG::PNG JPEG::JPEG PkgConfig::LIBZIP)
stipple_target_defaults(stipple_engine)

# Scenes: glTF 2.0 (tinygltf, Debian's shared build) and OBJ groups (through the engine's
# load_mesh) into a flat Scene, and the CPU reference of its evaluation (skinning, morph targets,
# animation).
# tinygltf's header is compiled in under a private namespace (scene/tiny_gltf_private.h says why):
# the header of libtinygltf-dev is used, its shared library is not linked.
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
add_library(stipple_scene
  scene/gltf_container.cpp
  scene/gltf_accessors.cpp
  scene/gltf_reader.cpp
  scene/gltf_animation.cpp
  scene/gltf_colour.cpp
  scene/scene_eval.cpp
  scene/obj_groups.cpp
  scene/triangle_match.cpp
  scene/scene_glb.cpp
  scene/gltf_draco.cpp
  scene/tiny_gltf_impl.cpp
)
target_include_directories(stipple_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_scene PUBLIC stipple_proto stipple_engine
                      PRIVATE nlohmann_json::nlohmann_json stipple_format draco::draco)
target_include_directories(stipple_scene SYSTEM PRIVATE ${TINYGLTF_INCLUDE_DIR})
stipple_target_defaults(stipple_scene)

# One pipeline for the CLI and the worker process.
add_library(stipple_pipeline
  pipeline/pipeline.cpp
  pipeline/progress_reporter.cpp
)
target_link_libraries(stipple_pipeline PUBLIC stipple_engine stipple_format stipple_baseline)
stipple_target_defaults(stipple_pipeline)

# `stipple build scene.glb`: one hierarchy per scene object through the pipeline above.
add_library(stipple_scene_build scene/scene_build.cpp)
target_link_libraries(stipple_scene_build PUBLIC stipple_scene stipple_pipeline PRIVATE stipple_format)
stipple_target_defaults(stipple_scene_build)

# The commands of the `stipple` command line tool (cli/commands.h), a library so the tests run
# them in-process: build (stipple_pipeline), info and export (stipple_format), measure
# (stipple_baseline), render (stipple_preview).
add_library(stipple_cli
  cli/arg_parser.cpp
  cli/build_command.cpp
  cli/info_command.cpp
  cli/export_command.cpp
  cli/measure_command.cpp
  cli/render_command.cpp
  cli/scene_render_command.cpp
  cli/tiles_command.cpp
  cli/refine_command.cpp
)
target_include_directories(stipple_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_cli PUBLIC stipple_proto
                      PRIVATE stipple_pipeline stipple_scene_build stipple_format stipple_baseline
                              stipple_preview stipple_scene_render)
stipple_target_defaults(stipple_cli)

# The `stipple` command line tool: main() maps the commands' typed errors to exit codes.
add_executable(stipple cli/main.cpp)
target_link_libraries(stipple PRIVATE stipple_cli)
stipple_target_defaults(stipple)

# The paper's baseline (RTA mesh simplification) and uniform random sampling, for the benchmarks
# and `stipple build --method simplification`. OpenMesh's Decimater lives in OpenMeshTools.
add_library(stipple_baseline
  baseline/simplification_hierarchy.cpp
  baseline/uniform_sampling.cpp
  baseline/point_cloud_ply.cpp
)
target_link_libraries(stipple_baseline PUBLIC stipple_engine PRIVATE OpenMeshCore OpenMeshTools)
stipple_target_defaults(stipple_baseline)

# Offscreen stipple rendering (OSMesa) with the shared shaders of proto/shaders, PNG previews.
# The shaders are embedded at build time, so the installed binary needs no source tree.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo cairo-pdf)
find_package(PNG REQUIRED)
# STIPPLE_SHADER_SOURCES: proto/CMakeLists.txt.
set(STIPPLE_SHADER_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/preview/shader_sources.h)
add_custom_command(
  OUTPUT ${STIPPLE_SHADER_HEADER}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${STIPPLE_SHADER_HEADER} "-DINPUTS=${STIPPLE_SHADER_SOURCES}"
          -P ${PROJECT_SOURCE_DIR}/proto/shaders/embed_shaders.cmake
  DEPENDS ${STIPPLE_SHADER_SOURCES} ${PROJECT_SOURCE_DIR}/proto/shaders/embed_shaders.cmake
  COMMENT "Embedding the stipple shaders"
  VERBATIM
)
add_library(stipple_preview
  preview/gl_api.cpp
  preview/camera.cpp
  preview/edges.cpp
  preview/png_io.cpp
  preview/point_chunks.cpp
  preview/point_deformer.cpp
  preview/renderer_gl.cpp
  preview/stipple_renderer.cpp
  preview/stipple_shapes.cpp
  preview/vector_output.cpp
  preview/previews.cpp
  preview/view_refinement.cpp
  ${STIPPLE_SHADER_HEADER}
)
target_include_directories(stipple_preview
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(stipple_preview PUBLIC stipple_proto
                      PRIVATE stipple_format stipple_engine PkgConfig::OSMESA PkgConfig::CAIRO
                              PNG::PNG)
stipple_target_defaults(stipple_preview)

# The stipple-worker process: claim from proto/queue, run the pipeline in a child process under
# limits, heartbeat, complete fenced on (job, attempt). No HTTP here.
# Scene results drawn at a time of a clip: the CPU pose of scene.glb, the GPU deformation pass
# (stipple_preview's PointDeformer), for `stipple render` / `export` of a scene build folder.
add_library(stipple_scene_render scene/scene_render.cpp scene/scene_draw.cpp)
target_link_libraries(stipple_scene_render PUBLIC stipple_scene stipple_preview
                      PRIVATE stipple_format nlohmann_json::nlohmann_json)
stipple_target_defaults(stipple_scene_render)

add_library(stipple_job_runner
  service/job_runner.cpp
)
target_include_directories(stipple_job_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stipple_job_runner PUBLIC stipple_proto)
stipple_target_defaults(stipple_job_runner)

add_library(stipple_worker_service
  service/worker_service.cpp
)
target_link_libraries(stipple_worker_service PUBLIC stipple_job_runner stipple_stores
                      stipple_pipeline PRIVATE stipple_preview stipple_scene_build
                                               stipple_scene_render)
stipple_target_defaults(stipple_worker_service)

add_executable(stipple-worker service/worker_main.cpp)
target_link_libraries(stipple-worker PRIVATE stipple_worker_service)
stipple_target_defaults(stipple-worker)
