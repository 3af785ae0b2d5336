openapi: 3.1.0
info:
  title: Stippler API
  version: 0.1.0
  description: |
    Upload a triangle mesh, get its point hierarchy (3D stippling after "graph-based point
    relaxation"). Jobs are durable (SQLite in the server's --data directory) and run in
    stipple-worker processes. Every error is application/problem+json (RFC 9457).
    With --token / STIPPLE_TOKEN set, every write (POST, DELETE) needs
    `Authorization: Bearer <token>`.

    Every route, before it is routed: a request head over 16 KiB, 100 fields or 8 KiB per
    field gets 431 (a request line over 8 KiB: 414); a head not complete within 10 s gets 408;
    a malformed head, a Content-Length that is not one non-negative integer, both
    Content-Length and Transfer-Encoding, or a Transfer-Encoding other than chunked gets 400;
    more open connections than --max-connections get 503. These answers are problem+json and
    close the connection, as does any answer that leaves part of a request body unread.
    The server listens on 127.0.0.1 unless started with --host.
servers:
  - url: http://127.0.0.1:8080
paths:
  /v1/jobs:
    post:
      summary: Upload a mesh and queue a job
      description: |
        Either multipart/form-data with a file field `mesh` and an optional field `options`
        (JSON, see JobOptions), or the raw mesh file as the body with the format in ?format= or
        the Content-Type (model/obj, model/stl, model/x-ply, model/x-off, model/gltf+json,
        model/gltf-binary) and options in
        ?options=<JSON>. The format comes from ?format=, then the Content-Type, then the
        extension of the uploaded file name (the name is used for nothing else).
        The same mesh bytes with the same options (threads aside) return the existing queued,
        running or succeeded job (200) instead of computing again. An Idempotency-Key header
        makes retries safe: the same key returns the job it created (200).
        A Content-Length over --max-upload (default 512 MiB) is refused with 413 before the
        body is read.
        A mesh with its files (OBJ + MTL + PNG/JPEG textures, issue 11; or a .gltf with its
        .bin and images, built as a scene) travels as one zip archive: the raw body with Content-Type application/zip (or ?format=zip), or the `mesh`
        part with a `.zip` file name. The worker unpacks it with limits enforced while reading
        (1000 entries, 2 GiB, an entry expanding over 200 times); absolute names, `..`, symbolic
        links and duplicate names are refused, and so are names in the mesh or MTL that leave the
        archive. Such refusals fail the job with fault "input" (nothing is written).
      parameters:
        - {name: format, in: query, schema: {type: string, enum: [obj, ply, stl, off, gltf, glb, zip]}}
        - {name: options, in: query, description: JobOptions as JSON (raw-body uploads),
           schema: {type: string}}
        - {name: Idempotency-Key, in: header, schema: {type: string, maxLength: 200}}
      requestBody:
        required: true
        content:
          multipart/form-data:
            schema:
              type: object
              required: [mesh]
              properties:
                mesh: {type: string, format: binary}
                options: {type: string, description: JobOptions as JSON}
                files:
                  type: array
                  items: {type: string, format: binary}
                  description: |
                    Files the mesh names (its MTL, the textures), each a part named `files` whose
                    file name is its path relative to the mesh (at most 256 parts, 255-byte names).
                    An absolute name, a `..` component, a backslash or a duplicate is refused with
                    400. The mesh and its files become one zip archive, the job's input.
          application/octet-stream:
            schema: {type: string, format: binary}
          application/zip:
            schema: {type: string, format: binary}
      responses:
        "202":
          description: Queued. Location is /v1/jobs/{id}.
          headers:
            Location: {schema: {type: string}}
          content:
            application/json: {schema: {$ref: "#/components/schemas/Job"}}
        "200":
          description: An existing job for the same content or Idempotency-Key.
          headers:
            Location: {schema: {type: string}}
          content:
            application/json: {schema: {$ref: "#/components/schemas/Job"}}
        "400":
          description: |
            Bad options, a form without or with more than one 'mesh' field, a refused 'files'
            part name, 'files' beside a zip mesh, or an upload that
            ended before its declared end (Content-Length, chunked terminator, closing
            boundary): no job is created from a partial body.
          content:
            application/problem+json: {schema: {$ref: "#/components/schemas/Problem"}}
        "401": {$ref: "#/components/responses/Problem"}
        "408": {$ref: "#/components/responses/Problem"}
        "413": {$ref: "#/components/responses/Problem"}
        "414": {$ref: "#/components/responses/Problem"}
        "415": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "431": {$ref: "#/components/responses/Problem"}
    get:
      summary: List jobs, newest first
      parameters:
        - {name: limit, in: query, schema: {type: integer, minimum: 1, maximum: 100, default: 20}}
        - {name: after, in: query, description: id of the last job of the previous page,
           schema: {type: string}}
      responses:
        "200":
          description: One page; `next` is the URL of the next page or null.
          content:
            application/json:
              schema:
                type: object
                properties:
                  jobs: {type: array, items: {$ref: "#/components/schemas/Job"}}
                  next: {type: [string, "null"]}
        "400": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The job, its progress and its result
      responses:
        "200":
          description: The job.
          content:
            application/json: {schema: {$ref: "#/components/schemas/Job"}}
        "404": {$ref: "#/components/responses/Problem"}
    delete:
      summary: Cancel a queued or running job; delete a finished one and its files
      responses:
        "200":
          description: Canceled (a running worker stops at its next heartbeat).
          content:
            application/json: {schema: {$ref: "#/components/schemas/Job"}}
        "204": {description: Deleted.}
        "401": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/events:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: Server-sent events on each status or progress change
      description: |
        `event: job` with the Job as data on every change of status, stage or fraction; the
        stream ends after a terminal status (succeeded, failed, canceled). `event: deleted`
        when the job disappears. Comment lines keep idle streams alive.
      responses:
        "200":
          description: An event stream.
          content:
            text/event-stream: {schema: {type: string}}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/hierarchy.drc:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The point hierarchy as Draco (see proto/hierarchy-format.md)
      responses: &result_file_responses
        "200": {$ref: "#/components/responses/ResultFile"}
        "206": {$ref: "#/components/responses/ResultRange"}
        "304": {$ref: "#/components/responses/NotModified"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "416":
          description: "No range overlaps the file; the answer has Content-Range: bytes */<size>."
          headers:
            Content-Range: {schema: {type: string}}
          content:
            application/problem+json: {schema: {$ref: "#/components/schemas/Problem"}}
  /v1/jobs/{id}/mesh.drc:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The repaired input mesh as Draco
      responses: *result_file_responses
  /v1/jobs/{id}/hierarchy.ply:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The point hierarchy as binary PLY
      responses: *result_file_responses
  /v1/jobs/{id}/stats.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: Build statistics
      responses: *result_file_responses
  /v1/jobs/{id}/preview.png:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The worker's preview, or any view rendered on demand
      description: |
        Without query parameters: the preview every job renders (three views side by side).
        With any of the parameters below: that view, rendered by a child `stipple render`
        process (never in the server), cached by its canonical parameters (so the same view in
        another spelling is the same file and ETag). At most `--render-concurrency` renders run
        at once (default 2); beyond that the answer is 503 with Retry-After. Unknown or
        out-of-range parameters answer 400. Views are cached over all jobs in at most 256 files
        and 256 MiB (least recently used evicted); one client (remote address) may cause at most
        20 new renders a minute and all clients together 120; beyond, 503 with Retry-After
        (cached views are still served).
      parameters: &view_parameters
        - {name: width, in: query, schema: {type: integer, minimum: 16, maximum: 2048, default: 1024}}
        - {name: height, in: query, schema: {type: integer, minimum: 16, maximum: 2048}, description: default = width}
        - {name: azimuth, in: query, schema: {type: number, minimum: -360, maximum: 360, default: 0}, description: degrees}
        - {name: elevation, in: query, schema: {type: number, minimum: -89.9, maximum: 89.9, default: 0}, description: degrees}
        - {name: distance, in: query, schema: {type: number, minimum: 1.05, maximum: 100, default: 3}, description: camera distance from the bounding sphere's centre in its radii}
        - {name: fov, in: query, schema: {type: number, minimum: 5, maximum: 120, default: 40}, description: "vertical field of view, degrees"}
        - {name: light, in: query, schema: {type: string, example: "1,1,1"}, description: "x,y,z[,intensity]: a light direction in view space"}
        - {name: max-size, in: query, schema: {type: number, minimum: 0.25, maximum: 32, default: 3}, description: maximum stipple diameter in pixels}
        - {name: saturation, in: query, schema: {type: number, minimum: 0, maximum: 1, default: 0.6}, description: maximum tone (the paper's saturation cap)}
        - {name: gamma, in: query, schema: {type: number, minimum: 0.05, maximum: 20, default: 1}, description: darkness curve}
        - {name: silhouettes, in: query, schema: {type: boolean}}
        - {name: edges, in: query, schema: {type: boolean}}
        - {name: edge-angle, in: query, schema: {type: number, minimum: 1, maximum: 179, default: 40}}
        - {name: transparent, in: query, schema: {type: boolean}, description: transparent stipple layer (no depth pass)}
        - {name: tone, in: query, schema: {type: string, enum: [lighting, colour, color, both]}, description: "what the darkness follows (issue 11): the lighting, the surface colour's albedo, or their product; default both when the model has colour, else lighting (color is read as colour)"}
        - {name: ink-from-colour, in: query, schema: {type: boolean}, description: "each stipple in its surface colour (models with colour; in SVG and PDF too: each circle its own fill)"}
      # Written out: YAML 1.2 (and so OpenAPI 3.1) has no "<<" merge key.
      responses:
        "200": {$ref: "#/components/responses/ResultFile"}
        "206": {$ref: "#/components/responses/ResultRange"}
        "304": {$ref: "#/components/responses/NotModified"}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "416": {$ref: "#/components/responses/Problem"}
        "500": {$ref: "#/components/responses/Problem"}
        "503":
          description: The renderer is saturated; retry after the Retry-After seconds.
          headers:
            Retry-After: {schema: {type: integer}}
          content:
            application/problem+json: {schema: {$ref: "#/components/schemas/Problem"}}
  /v1/jobs/{id}/view.svg:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: Any view as a vector drawing (SVG)
      description: |
        The stipples the PNG of the same view draws (same parameters as `preview.png`), each a
        `<circle>` of its drawn size in the stipple colour (with `ink-from-colour` on a model
        with colour: each circle with its own `fill`, the surface colour), visible sharp edges (with `edges`) as
        one stroked `<path>`, the paper as a background `<rect>`; viewBox in pixels of `width` ×
        `height`, page size in mm at 96 dpi. Rendered by a child `stipple render`, cached and
        bounded like the `preview.png` views.
      parameters: *view_parameters
      responses:
        "200":
          description: The drawing
          headers:
            ETag: {schema: {type: string}}
          content:
            image/svg+xml: {schema: {type: string}}
        "304": {description: Not modified (If-None-Match)}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "500": {$ref: "#/components/responses/Problem"}
        "503":
          description: The renderer is saturated or the render budget is spent; retry after Retry-After.
          headers:
            Retry-After: {schema: {type: integer}}
          content:
            application/problem+json: {schema: {$ref: "#/components/schemas/Problem"}}
  /v1/jobs/{id}/view.pdf:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: Any view as a vector drawing (PDF, one page)
      description: As `view.svg`, written by cairo's PDF surface; page size in points at 96 dpi.
      parameters: *view_parameters
      responses:
        "200":
          description: The drawing
          headers:
            ETag: {schema: {type: string}}
          content:
            application/pdf: {schema: {type: string, format: binary}}
        "304": {description: Not modified (If-None-Match)}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "500": {$ref: "#/components/responses/Problem"}
        "503":
          description: The renderer is saturated or the render budget is spent; retry after Retry-After.
          headers:
            Retry-After: {schema: {type: integer}}
          content:
            application/problem+json: {schema: {$ref: "#/components/schemas/Problem"}}
  /v1/jobs/{id}/thumbnail.png:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: A small rendered thumbnail (when the worker produced one)
      responses: *result_file_responses
  # Scene jobs (a .glb / .gltf upload; proto/scene-format.md): the index, the playable scene and
  # each object's hierarchy files instead of the single-mesh files above.
  /v1/jobs/{id}/scene.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The scene index (objects, their points and faces, clips; proto/scene-format.md)
      responses: *result_file_responses
  /v1/jobs/{id}/scene.glb:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The objects' faces, nodes, skins, morph targets and clips as glTF 2.0 binary
      responses: *result_file_responses
  /v1/jobs/{id}/objects/{object}/hierarchy.drc:
    parameters: &scene_object_parameters
      - $ref: "#/components/parameters/JobId"
      - {name: object, in: path, required: true, description: the object's index in scene.json,
         schema: {type: string, pattern: "^[0-9]{1,6}$"}}
    get:
      summary: Object k's point hierarchy as Draco (proto/hierarchy-format.md)
      responses: *result_file_responses
  /v1/jobs/{id}/objects/{object}/mesh.drc:
    parameters: *scene_object_parameters
    get:
      summary: Object k's rest mesh as Draco
      responses: *result_file_responses
  /v1/jobs/{id}/objects/{object}/hierarchy.ply:
    parameters: *scene_object_parameters
    get:
      summary: Object k's point hierarchy as binary PLY
      responses: *result_file_responses
  /v1/jobs/{id}/objects/{object}/stats.json:
    parameters: *scene_object_parameters
    get:
      summary: Object k's build statistics
      responses: *result_file_responses
  /v1/jobs/{id}/tiles/index.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The index of the tiled hierarchy (proto/hierarchy-format.md, "Tiles")
      description: |
        Every tile's id, level range, point count, hierarchy index range, bounding box, radius
        range, error bounds, byte size and SHA-256. Immutable like every result file (strong
        ETag, 304, Range).
      responses: *result_file_responses
  /v1/jobs/{id}/tiles/{tile}:
    parameters:
      - $ref: "#/components/parameters/JobId"
      - {name: tile, in: path, required: true,
         description: "a tile's file as listed in index.json: root.drc or L<level>-k<kd path>.drc",
         schema: {type: string, pattern: "^[A-Za-z0-9-]{1,80}\\.drc$"}}
    get:
      summary: One tile, a Draco point cloud (proto/hierarchy-format.md, "Tiles")
      description: |
        A name the job's index does not list answers 404 (problem+json); a name outside the
        pattern is no route (404). The ETag is the tile's SHA-256, the same as in index.json.
      responses: *result_file_responses
  /v1/jobs/{id}/refine/index.json:
    parameters:
      - $ref: "#/components/parameters/JobId"
    get:
      summary: The refinement grid of a job (proto/hierarchy-format.md, "Refinement blocks")
      description: |
        Finer levels on demand for deep zoom (issue 13): the octree cube (origin, side), the
        refinement levels (radius, block depth) and the level-1 blocks that meet the mesh.
        Computed on first use by a child `stipple refine` and cached; immutable (strong ETag =
        SHA-256, 304). 404 for a job without mesh.drc, 409 before it succeeded, 503 with
        Retry-After while the refiner is busy or off.
      responses:
        "200": {description: "The index (application/json)"}
        "304": {description: Not modified (If-None-Match)}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "500": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/refine/{block}:
    parameters:
      - $ref: "#/components/parameters/JobId"
      - {name: block, in: path, required: true,
         description: "<level>-<x>-<y>-<z>.drc: refinement level k >= 1 and the block's integer coordinates at the level's block depth (index.json)",
         schema: {type: string, pattern: "^[A-Za-z0-9-]{1,80}\\.drc$"}}
    get:
      summary: One refinement block, a Draco point cloud in the tile encoding
      description: |
        The level-k points of the block, the same points `stipple render` draws there, computed
        on demand by a child `stipple refine` from the job's hierarchy.drc, mesh.drc and seed and
        cached in the job's cache folder. 204 when the block has no points. Immutable (strong
        ETag = SHA-256, 304). 400 for a malformed id, 404 for a block outside the job's grid
        (level or coordinates), 422 when the block needs more than the server's cap of points,
        503 with Retry-After when the server runs its limit of refinements at once.
      responses:
        "200": {description: "The block (application/octet-stream, Draco)"}
        "204": {description: The block has no points}
        "304": {description: Not modified (If-None-Match)}
        "400": {$ref: "#/components/responses/Problem"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
        "500": {$ref: "#/components/responses/Problem"}
        "503": {$ref: "#/components/responses/Problem"}
  /healthz:
    get:
      summary: Liveness and the supervised workers
      responses:
        "200":
          description: OK
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {type: string, const: ok}
                  queued: {type: integer}
                  running: {type: integer}
                  workers:
                    type: array
                    items:
                      type: object
                      properties:
                        id: {type: string}
                        pid: {type: integer, description: 0 while being restarted}
                        restarts: {type: integer}
        "503":
          description: |
            The job store cannot be read or written now (read-only database, full disk, I/O
            error; `status: unavailable`), or the server is starting and has not opened it yet
            (`status: starting`, `Retry-After: 1`: a PostgreSQL store that cannot be reached is
            tried again with a growing pause for `--store-wait-seconds`). While starting, every
            other route answers 503 `application/problem+json` with `Retry-After: 1`.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {type: string, enum: [unavailable, starting]}
                  detail: {type: string}
  /metrics:
    get:
      summary: Prometheus metrics
      description: |
        stipple_queue_depth, stipple_jobs{state}, stipple_job_seconds (summary of succeeded
        jobs), stipple_workers, stipple_worker_restarts_total.
      responses:
        "200":
          description: Prometheus text format 0.0.4.
          content:
            text/plain: {schema: {type: string}}
  /:
    get:
      summary: The web client
      description: |
        The built web client (web_client/dist, or --web DIR) with its assets under `/`; without
        one, a page saying how to build it. Not part of the API.
      responses:
        "200":
          description: HTML.
          content:
            text/html: {schema: {type: string}}
components:
  parameters:
    JobId:
      name: id
      in: path
      required: true
      description: 32 lowercase hex digits (128 random bits)
      schema: {type: string, pattern: "^[0-9a-f]{32}$"}
  responses:
    ResultFile:
      description: |
        The file. Immutable: strong ETag (SHA-256 of the content), Cache-Control immutable,
        Accept-Ranges bytes.
      headers:
        ETag: {schema: {type: string}}
      content:
        application/octet-stream: {schema: {type: string, format: binary}}
    ResultRange:
      description: |
        The requested byte ranges (RFC 9110): clipped to the file, overlapping or adjacent ones
        coalesced; one range has Content-Range, several are multipart/byteranges. A Range that is
        invalid, names another unit than bytes, has more than 16 specs, or comes with an If-Range
        that is not the ETag is ignored (200, the whole file).
    NotModified: {description: If-None-Match matched the ETag.}
    Problem:
      description: An RFC 9457 problem.
      content:
        application/problem+json: {schema: {$ref: "#/components/schemas/Problem"}}
  schemas:
    Problem:
      type: object
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          description: |
            One of the catalogue (proto/errors/problems.h), each with a fixed title and status:
            bad-request 400, invalid-options 400, unauthorized 401, not-found 404,
            method-not-allowed 405, request-timeout 408, conflict 409, payload-too-large 413,
            uri-too-long 414, unsupported-format 415, range-not-satisfiable 416, invalid-mesh 422,
            limit-exceeded 422, header-too-large 431, internal 500, attempts-exhausted 500,
            unavailable 503; about:blank for any other status.
          enum: [/problems/bad-request, /problems/invalid-options, /problems/unauthorized,
                 /problems/not-found, /problems/method-not-allowed, /problems/request-timeout,
                 /problems/conflict, /problems/payload-too-large, /problems/uri-too-long,
                 /problems/unsupported-format, /problems/range-not-satisfiable,
                 /problems/invalid-mesh, /problems/limit-exceeded, /problems/header-too-large,
                 /problems/internal, /problems/attempts-exhausted, /problems/unavailable,
                 "about:blank"]
        title: {type: string}
        status: {type: integer}
        detail: {type: string}
        fault:
          type: string
          enum: [input, internal]
          description: In a failed job's error - was the input at fault, or were we?
    JobOptions:
      type: object
      additionalProperties: false
      properties:
        points: {type: integer, minimum: 100, maximum: 20000000, default: 100000}
        seed: {type: integer, minimum: 0, default: 1}
        threads: {type: integer, minimum: 0, maximum: 256, default: 0}
        method: {type: string, enum: [graph, simplification], default: graph}
        lossless: {type: boolean, default: false}
        relaxation: {type: string, enum: [ours, paper], default: ours, description: "graph method only; paper = the paper as written (docs/ALGORITHM.md)"}
        objects:
          type: object
          maxProperties: 4096
          description: |
            Scenes only (.gltf, .glb, OBJ with groups; proto/scene-format.md "Per-object options"):
            per-object points and default styles keyed by object name (at most 1024 bytes).
            Objects not named share what the named counts leave of `points` by area (at least
            100 each). The named points sum to at most 20000000. A field or value out of bounds
            is 400 here; a name the scene does not have fails the job (fault input, 422) with a
            detail that lists the scene's objects. A single mesh with `objects` fails the job.
          additionalProperties:
            type: object
            additionalProperties: false
            properties:
              points: {type: integer, minimum: 0, maximum: 20000000}
              style: {type: string, enum: [stippled, transparent, shaded, hidden]}
    Job:
      type: object
      properties:
        id: {type: string}
        status: {type: string, enum: [queued, running, succeeded, failed, canceled]}
        progress:
          type: object
          properties:
            stage: {type: string, description: "queued, claimed, load, ..., done"}
            fraction: {type: number, minimum: 0, maximum: 1}
        created: {type: [string, "null"], format: date-time}
        started: {type: [string, "null"], format: date-time}
        finished: {type: [string, "null"], format: date-time}
        attempts: {type: integer}
        options: {$ref: "#/components/schemas/JobOptions"}
        result:
          type: [object, "null"]
          properties:
            points: {type: integer}
            levels: {type: integer}
            seconds: {type: number}
            files:
              type: object
              description: |
                Every result file by its path in the result folder: hierarchy.drc, ...,
                tiles/index.json and tiles/<tile>.drc (the tiled hierarchy).
              additionalProperties:
                type: object
                properties:
                  size: {type: integer}
                  sha256: {type: string}
        error:
          oneOf:
            - {type: "null"}
            - {$ref: "#/components/schemas/Problem"}
        links:
          type: object
          description: "self, events, and one link per result file once succeeded (tiles: tiles/index.json)"
          additionalProperties: {type: string}
