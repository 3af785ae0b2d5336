# The web client (TypeScript, Vite, three.js, draco3d), built with npm into web_client/dist, which
# stipple-server serves at `/`. `npm ci` runs only when node_modules is missing or the lock file
# is newer than the installed tree (npm writes node_modules/.package-lock.json on every install).
if(NOT STIPPLE_BUILD_WEB)
  return()
endif()

find_program(STIPPLE_NPM npm)
find_program(STIPPLE_NODE node)
# Several build folders may share this source folder: serialise npm on a lock of package.json.
find_program(STIPPLE_FLOCK flock)
set(web_lock "")
if(STIPPLE_FLOCK)
  set(web_lock ${STIPPLE_FLOCK} ${CMAKE_CURRENT_SOURCE_DIR}/package.json)
endif()
if(NOT STIPPLE_NPM OR NOT STIPPLE_NODE)
  message(WARNING "STIPPLE_BUILD_WEB is ON but node/npm are missing: the web client is not built")
  return()
endif()

set(STIPPLE_WEB_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "web_client source folder")
set(STIPPLE_WEB_DIST ${CMAKE_CURRENT_SOURCE_DIR}/dist CACHE INTERNAL "built web client")

set(web_installed ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/.package-lock.json)
add_custom_command(
  OUTPUT ${web_installed}
  COMMAND ${web_lock} ${STIPPLE_NPM} ci --no-audit --no-fund
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${CMAKE_CURRENT_SOURCE_DIR}/package.json
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "npm ci (web_client)"
  VERBATIM)

set(web_sources
  index.html
  vite.config.ts
  tsconfig.json
  src/main.ts
  src/style.css
  src/api.ts
  src/lod.ts
  src/options.ts
  src/draco/decode.ts
  src/draco/worker.ts
  src/draco/client.ts
  src/pages/dom.ts
  src/pages/upload.ts
  src/pages/jobs.ts
  src/pages/viewer.ts
  src/pages/local.ts
  src/pages/view_page.ts
  src/viewer/edges.ts
  src/viewer/gl.ts
  src/viewer/renderer.ts
  src/viewer/export_menu.ts
  src/scene/gltf.ts
  src/scene/pose.ts
  src/scene/scene_renderer.ts
  src/scene/scene_state.ts
  src/pages/scene_viewer.ts
  ${STIPPLE_SHADER_SOURCES}
)
list(TRANSFORM web_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ REGEX "^[^/]")

add_custom_command(
  OUTPUT ${STIPPLE_WEB_DIST}/index.html
  COMMAND ${web_lock} ${STIPPLE_NPM} run build
  DEPENDS ${web_installed} ${web_sources}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "npm run build (web_client -> web_client/dist)"
  VERBATIM)
add_custom_target(stipple_web ALL DEPENDS ${STIPPLE_WEB_DIST}/index.html)
