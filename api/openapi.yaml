openapi: 3.1.0
# Terrell v1 HTTP API. This file is embedded into the binary (api/CMakeLists.txt) and served at
# GET /v1/openapi.yaml.
info:
  title: Terrell
  version: 0.1.0
  summary: Headless special-relativistic rendering (Weiskopf 1999) of glTF 2.0 scenes.
  description: |
    Give Terrell a glTF 2.0 scene, an observer pose and a velocity (a fraction of c) and it returns
    the picture the moving observer sees, as PNG or EXR, with per-stage timings.

    Conventions: world = glTF scene space (right-handed, +Y up, metres), every scene object at
    rest in it. A camera looks along its local -Z with +Y up; an orientation is a unit quaternion
    [x, y, z, w] (glTF order) taking camera axes to world axes as seen by the moving observer.
    Velocities are beta = v / c in world axes, |beta| < 0.999999 (the bound itself is refused).

    Errors are RFC 9457 problem details (application/problem+json). A body that is not JSON,
    is nested deeper than the limit (64 levels), has duplicate keys, or has a member of the wrong
    JSON type or an unknown name is a 400; values of the right type that cannot be honoured
    (|beta| >= 1, a zero-sized image, an unknown format) are a 422. The problem's `field` names
    the offending member by its JSON path, e.g. `observer.velocity[1]` or
    `frames[3].image.width`.

    HTTP: connections are kept alive (HTTP/1.1, or 1.0 with `Connection: keep-alive`) for a few
    seconds idle and a capped number of requests (`/v1/info` limits). `Expect: 100-continue` is
    answered before the body is read. Every GET route also answers HEAD; every route answers
    OPTIONS with `Allow`; any other method (TRACE and the like included) is a 405 with `Allow`.
    Every answer carries `X-Request-Id` (the client's own when it sends 1-128 characters of
    `[A-Za-z0-9._:-]`, else a new one); a problem names it as its `instance`
    (`urn:terrell:request:<id>`), and the service's access log has it too.

    Access: a service started with `--auth-tokens-file` needs `Authorization: Bearer <token>` on
    every route but `/healthz`, `/readyz` and the viewer's page (`/`, `/viewer`, `/viewer/{file}`)
    (401 with `WWW-Authenticate: Bearer` otherwise);
    `/metrics` needs a token of `--metrics-tokens-file` when that is set, and is open otherwise.
    Scenes and batches belong to the token that made them: another token gets 404, as for an id
    that does not exist. Without a tokens file every route is open (`/v1/info` says which:
    `auth`). TLS is the proxy's (the compose nginx, a Kubernetes ingress).
servers:
  - url: /
security:
  - bearerAuth: []
tags:
  - name: render
    description: Single frames.
  - name: scenes
    description: Uploaded scenes, content-addressed ("sha256:<hex>") and cached.
  - name: batches
    description: Many frames of one scene, persisted on disk and rendered in the background.
  - name: service
    description: Health, readiness, metrics and information.
  - name: viewer
    description: The service's own page for looking at frames and batches in a browser.

paths:
  /v1/render:
    post:
      tags: [render]
      operationId: render
      summary: Render one frame.
      description: |
        The scene is the built-in box room unless the body names one. Without a pose the first
        scene camera is used, else a pose outside the scene's bounds (from +Z, a little above)
        that frames its bounding sphere, looking at its centre. Given values always win.

        The response is the encoded image (`image/png` or `image/x-exr`, by `image.format`),
        or, when the request's Accept header includes `application/json`, a JSON object with the
        image in base64, the resolved view and the timings. Every response carries a
        `Server-Timing` header with the stage timings in milliseconds.
      requestBody:
        required: false
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/RenderRequest'
            examples:
              default:
                summary: The built-in box room at beta = 0.9 toward its far wall
                value:
                  observer:
                    velocity: [0, 0, -0.9]
              full:
                summary: Every member
                value:
                  scene:
                    id: sha256:0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef
                  observer:
                    position: [0, 1, 5]
                    look_at: [0, 1, 0]
                    up: [0, 1, 0]
                    velocity: [0.5, 0, 0]
                  image:
                    width: 1024
                    height: 768
                    fov_y: 70
                    format: exr
                  render:
                    method: sphere
                    face_size: 0
                    tessellation: 0
          multipart/form-data:
            schema:
              $ref: '#/components/schemas/RenderMultipart'
            encoding:
              request:
                contentType: application/json
      responses:
        '200':
          description: The rendered frame.
          headers:
            Server-Timing:
              $ref: '#/components/headers/ServerTiming'
          content:
            image/png:
              schema:
                type: string
                contentMediaType: image/png
            image/x-exr:
              schema:
                type: string
                contentMediaType: image/x-exr
            application/json:
              schema:
                $ref: '#/components/schemas/RenderResult'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMedia'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '500':
          $ref: '#/components/responses/InternalError'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/scenes:
    get:
      tags: [scenes]
      operationId: listScenes
      summary: The scenes this token uploaded that are still stored.
      description: Most recently used first, at most 100.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The scenes.
          content:
            application/json:
              schema:
                type: object
                required: [scenes]
                properties:
                  scenes:
                    type: array
                    maxItems: 100
                    items:
                      $ref: '#/components/schemas/SceneSummary'
    post:
      tags: [scenes]
      operationId: uploadScene
      summary: Upload a scene.
      description: |
        Loads and validates the scene and stores it under its content id: "sha256:" + the SHA-256
        of its files (names and bytes, in name order), so the same upload gives the same id.
        Scenes are cached with LRU eviction; a request naming an evicted id gets a 404 and should
        upload again.

        As JSON: `{"glb_base64": "..."}` or `{"gltf": {...}}` (a .gltf whose buffers and images
        are data: URIs). As multipart/form-data: one part per file, each with a filename (a .glb,
        or one .gltf and every file it names, by the names its URIs use).
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SceneUpload'
          multipart/form-data:
            schema:
              $ref: '#/components/schemas/SceneFiles'
      responses:
        '201':
          description: Stored.
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SceneSummary'
          links:
            GetScene:
              operationId: getScene
              parameters:
                id: '$response.body#/id'
            RenderScene:
              operationId: render
              requestBody:
                scene:
                  id: '$response.body#/id'
                image:
                  width: 32
                  height: 32
            DeleteScene:
              operationId: deleteScene
              parameters:
                id: '$response.body#/id'
        '200':
          description: The same scene was already stored.
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SceneSummary'
          links:
            GetScene:
              operationId: getScene
              parameters:
                id: '$response.body#/id'
            RenderScene:
              operationId: render
              requestBody:
                scene:
                  id: '$response.body#/id'
                image:
                  width: 32
                  height: 32
            DeleteScene:
              operationId: deleteScene
              parameters:
                id: '$response.body#/id'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMedia'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/scenes/{id}:
    parameters:
      - $ref: '#/components/parameters/SceneId'
    get:
      tags: [scenes]
      operationId: getScene
      summary: A stored scene's summary.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The scene.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SceneSummary'
        '404':
          $ref: '#/components/responses/NotFound'
    delete:
      tags: [scenes]
      operationId: deleteScene
      summary: Remove a stored scene from the cache.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '204':
          description: Removed.
        '404':
          $ref: '#/components/responses/NotFound'

  /v1/batches:
    get:
      tags: [batches]
      operationId: listBatches
      summary: The batches this token made that are still kept.
      description: >-
        Queued, running and finished batches not yet expired or deleted, newest first, at most
        100.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The batches.
          content:
            application/json:
              schema:
                type: object
                required: [batches]
                properties:
                  batches:
                    type: array
                    maxItems: 100
                    items:
                      $ref: '#/components/schemas/BatchStatus'
        '503':
          $ref: '#/components/responses/Unavailable'
    post:
      tags: [batches]
      operationId: createBatch
      summary: Queue a batch of frames.
      description: |
        The frames are listed (`frames`) or interpolated along a camera path (`path`). The batch
        is validated (every frame, and the scene must load) and persisted before the response;
        frames are rendered in the background and survive a restart.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/BatchRequest'
            examples:
              path:
                summary: A fly-by accelerating to 0.9 c
                value:
                  image: {width: 640, height: 360}
                  path:
                    keyframes:
                      - {position: [-5, 1, 5], look_at: [0, 1, 0], velocity: [0, 0, 0]}
                      - {position: [5, 1, 5], look_at: [0, 1, 0], velocity: [0.9, 0, 0]}
                    frames: 120
          multipart/form-data:
            schema:
              $ref: '#/components/schemas/BatchMultipart'
            encoding:
              request:
                contentType: application/json
      responses:
        '202':
          description: Accepted and queued.
          headers:
            Location:
              $ref: '#/components/headers/Location'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/BatchCreated'
          links:
            GetBatch:
              operationId: getBatch
              parameters:
                id: '$response.body#/id'
            GetArchive:
              operationId: getBatchArchive
              parameters:
                id: '$response.body#/id'
            DeleteBatch:
              operationId: deleteBatch
              parameters:
                id: '$response.body#/id'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '404':
          $ref: '#/components/responses/NotFound'
        '408':
          $ref: '#/components/responses/RequestTimeout'
        '413':
          $ref: '#/components/responses/TooLarge'
        '415':
          $ref: '#/components/responses/UnsupportedMedia'
        '422':
          $ref: '#/components/responses/Unprocessable'
        '429':
          $ref: '#/components/responses/TooManyRequests'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          description: >-
            Insufficient storage: the batch folders are over their quota (`max_disk_bytes` in
            GET /v1/info limits), or the data folder's file system has less free space than
            `min_free_bytes` plus the batch's own bytes. Nothing was stored. Delete finished
            batches or wait for them to expire (`batch_ttl_s`).
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'

  /v1/batches/{id}:
    parameters:
      - $ref: '#/components/parameters/BatchId'
    get:
      tags: [batches]
      operationId: getBatch
      summary: A batch's progress.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The batch's state.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/BatchStatus'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'
    delete:
      tags: [batches]
      operationId: deleteBatch
      summary: Delete a batch and its files (a queued or running one is cancelled first).
      description: >-
        A finished or queued batch's files are removed before the response. A running batch is
        cancelled; its files are removed as soon as the frame in progress finishes. Either way
        the batch answers 404 from the moment this returns. Finished (done, failed or
        cancelled) batches are also removed on their own `batch_ttl_s` seconds after they
        finished (GET /v1/info limits; 0 keeps them), and then answer 404.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '204':
          description: Deleted (or, for a running batch, cancelled and about to be removed).
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/batches/{id}/frames/{n}:
    parameters:
      - $ref: '#/components/parameters/BatchId'
      - name: n
        in: path
        required: true
        description: Frame number, from 0.
        schema:
          type: integer
          minimum: 0
    get:
      tags: [batches]
      operationId: getBatchFrame
      summary: One finished frame.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The frame, in the format its request asked for.
          content:
            image/png:
              schema:
                type: string
                contentMediaType: image/png
            image/x-exr:
              schema:
                type: string
                contentMediaType: image/x-exr
        '404':
          description: No such batch or frame, or the frame is not finished yet.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          $ref: '#/components/responses/Unavailable'

  /v1/batches/{id}/archive:
    parameters:
      - $ref: '#/components/parameters/BatchId'
    get:
      tags: [batches]
      operationId: getBatchArchive
      summary: Every finished frame and timings.json as a tar archive.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The archive.
          content:
            application/x-tar:
              schema:
                type: string
                contentMediaType: application/x-tar
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'
        '507':
          description: The archive would put the batch folders over their quota.
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'

  /:
    get:
      tags: [viewer]
      operationId: viewerRoot
      summary: The viewer page (the same as /viewer).
      security: []
      responses:
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          $ref: '#/components/responses/ViewerPage'

  /viewer:
    get:
      tags: [viewer]
      operationId: viewer
      summary: The viewer page.
      description: >-
        One HTML page with its script and styles (`/viewer/viewer.js`, `/viewer/viewer.css`),
        built into the program: it renders with POST /v1/render while its controls move, uploads
        scenes and starts and follows batches. It fetches only from this origin, by relative
        URLs (so it works behind a proxy under a path prefix); its API calls carry the bearer
        token typed into it when the service has tokens.
      security: []
      responses:
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          $ref: '#/components/responses/ViewerPage'

  /viewer/{file}:
    parameters:
      - name: file
        in: path
        required: true
        schema:
          type: string
          pattern: '^[A-Za-z0-9._-]{1,64}$'
    get:
      tags: [viewer]
      operationId: viewerFile
      summary: The viewer's script, styles or icon.
      security: []
      responses:
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The file.
          headers:
            Content-Security-Policy:
              $ref: '#/components/headers/ContentSecurityPolicy'
          content:
            text/javascript:
              schema:
                type: string
            text/css:
              schema:
                type: string
            image/svg+xml:
              schema:
                type: string
        '404':
          $ref: '#/components/responses/NotFound'

  /healthz:
    get:
      tags: [service]
      operationId: healthz
      summary: Liveness; 200 while the process serves requests.
      security: []
      responses:
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: Alive.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status:
                    const: alive

  /readyz:
    get:
      tags: [service]
      operationId: readyz
      summary: Readiness; 200 once a GL context renders, 503 otherwise.
      security: []
      responses:
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: Ready.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status:
                    const: ready
        '503':
          $ref: '#/components/responses/Unavailable'

  /metrics:
    get:
      tags: [service]
      operationId: metrics
      summary: Prometheus metrics (text exposition format 0.0.4).
      security:
        - metricsBearer: []
        - {}
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The metrics.
          content:
            text/plain:
              schema:
                type: string

  /v1/info:
    get:
      tags: [service]
      operationId: info
      summary: Version, renderer backend and GL strings, configured limits.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: Information about this instance.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Info'

  /v1/openapi.yaml:
    get:
      tags: [service]
      operationId: openapi
      summary: This document.
      responses:
        '401':
          $ref: '#/components/responses/Unauthorized'
        '400':
          $ref: '#/components/responses/BadRequest'
        '200':
          description: The OpenAPI 3.1 document (a YAML mapping).
          content:
            application/yaml:
              schema:
                type: object

components:
  parameters:
    SceneId:
      name: id
      in: path
      required: true
      description: A scene id as returned by POST /v1/scenes.
      schema:
        $ref: '#/components/schemas/SceneId'
    BatchId:
      name: id
      in: path
      required: true
      description: A batch id as returned by POST /v1/batches.
      schema:
        type: string
        pattern: '^b-[0-9a-f]{32}$'

  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: >-
        A token of the service's --auth-tokens-file (enforced only when the service has one).
    metricsBearer:
      type: http
      scheme: bearer
      description: A token of --metrics-tokens-file, for /metrics (open when none is set).
  headers:
    ContentSecurityPolicy:
      description: >-
        Only this origin's scripts, styles, images (and blob: images the page makes from
        frames) and fetches; no inline script or style; never framed.
      schema:
        type: string
    WWWAuthenticate:
      description: >-
        `Bearer realm="terrell"`, with `error="invalid_token"` when a token came and is not known.
      schema:
        type: string
    Location:
      description: The created resource.
      schema:
        type: string
        format: uri-reference
    RetryAfter:
      description: Seconds to wait before retrying.
      schema:
        type: integer
        minimum: 1
    RequestId:
      description: >-
        The request's id: the client's X-Request-Id when sane (1-128 characters of
        [A-Za-z0-9._:-]), else one the service made; also in the access log and as a problem's
        `instance`.
      schema:
        type: string
        pattern: '^[A-Za-z0-9._:-]{1,128}$'
    ServerTiming:
      description: >-
        Stage timings in milliseconds (faces_render, faces_transfer, sphere, readback, encode,
        total, queue, scene_load), as `name;dur=ms` entries.
      schema:
        type: string

  responses:
    ViewerPage:
      description: The page (HTML).
      headers:
        Content-Security-Policy:
          $ref: '#/components/headers/ContentSecurityPolicy'
      content:
        text/html:
          schema:
            type: string
    Unauthorized:
      description: >-
        The service needs a bearer token and the request had none, or one it does not know.
      headers:
        WWW-Authenticate:
          $ref: '#/components/headers/WWWAuthenticate'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          example:
            type: /problems/unauthorized
            title: Unauthorized
            status: 401
            detail: 'this service needs a bearer token: send Authorization: Bearer <token>'
            field: Authorization
    BadRequest:
      description: >-
        Malformed request: not JSON, nested too deep, duplicate keys, a member of the wrong type
        or an unknown member, malformed multipart framing, a path with a malformed %-escape or a
        control character.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          example:
            type: /problems/malformed-request
            title: Malformed request
            status: 400
            detail: observer.velocity[1] must be a number (got a string)
            field: observer.velocity[1]
    NotFound:
      description: No such scene, batch or frame.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    RequestTimeout:
      description: The request body did not arrive within the request timeout (--timeout-ms).
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    TooLarge:
      description: >-
        The body, an upload or the scene's files are over their byte limit, or what the request
        needs in memory (its body, its decoded textures) is over the service's whole memory budget.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    UnsupportedMedia:
      description: The Content-Type is neither application/json nor multipart/form-data.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unprocessable:
      description: >-
        Well-formed but not honourable: a value out of range (|beta| >= 1, image size, fov_y),
        an invalid or unsupported scene, a limit (pixels, frames, vertices) exceeded.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
          example:
            type: /problems/invalid-argument
            title: Invalid argument
            status: 422
            detail: observer.velocity must have |beta| < 0.999999 (got |beta| = 1.2)
            field: observer.velocity
    TooManyRequests:
      description: Too many requests from this client; retry after the given delay.
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    InternalError:
      description: A rendering (GL) or I/O failure, or a bug.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unavailable:
      description: >-
        Overloaded (the render queue is full, the service's memory budget cannot hold the
        request's body or its scene's decoded textures now, or this client already has its
        limit of requests in progress), the request's deadline passed (the render is stopped
        there, scene loading included), no GL context, or the service is shutting down. Retry
        after the given delay.
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'

  schemas:
    Vec3:
      type: array
      items:
        type: number
      minItems: 3
      maxItems: 3
    Quaternion:
      description: Unit quaternion [x, y, z, w] (glTF order), camera axes -> world axes.
      type: array
      items:
        type: number
      minItems: 4
      maxItems: 4

    Observer:
      description: >-
        The observer's pose and velocity. Pose default: the scene's first camera; without one, a
        pose outside the scene's bounds (from +Z, a little above) framing its bounding sphere,
        looking at its centre. Give either `orientation` or `look_at` (with optional `up`).
      type: object
      additionalProperties: false
      properties:
        position:
          $ref: '#/components/schemas/Vec3'
          description: Eye position, world metres. Default, see above.
        orientation:
          $ref: '#/components/schemas/Quaternion'
          description: >-
            Camera -> world rotation as a unit quaternion [x, y, z, w] (length within 1e-3 of 1).
            Not together with look_at. Default, see above.
        look_at:
          $ref: '#/components/schemas/Vec3'
          description: A world point to look at, instead of orientation; must differ from position.
        up:
          $ref: '#/components/schemas/Vec3'
          description: With look_at only; the image's up hint, not parallel to the view direction.
          default: [0, 1, 0]
        velocity:
          $ref: '#/components/schemas/Vec3'
          description: Beta = v / c in world axes; |beta| must be below 0.999999 (exclusive).
          default: [0, 0, 0]
        time:
          type: number
          description: >-
            The observer's world time t_obs, in metres of light travel (c = 1). Moving nodes
            (scene.motions, TERRELL_motion) are seen where the light reaching the eye at this
            time left them; a scene at rest looks the same at every time. At most 1e9 m
            (3.3 s) either way.
          minimum: -1000000000
          maximum: 1000000000
          default: 0

    Motion:
      description: >-
        Node `node` (its name, which exactly one node must have, or its index in the file's
        nodes) moves with constant `velocity`, overriding the file's TERRELL_motion; [0, 0, 0]
        stops it. Its children move with it; its glTF pose places it at world time 0, in its own
        rest frame (Lorentz-contracted along the velocity in the world frame). A node under
        another moving node is refused (422), as are unknown nodes and nodes named twice.
      type: object
      additionalProperties: false
      required: [node, velocity]
      properties:
        node:
          oneOf:
            - {type: string, minLength: 1}
            - {type: integer, minimum: 0}
        velocity:
          $ref: '#/components/schemas/Vec3'
          description: u = v / c in world axes; |u| must be below 0.999999 (exclusive).

    Motions:
      type: array
      maxItems: 256
      items:
        $ref: '#/components/schemas/Motion'

    Image:
      description: The output image.
      type: object
      additionalProperties: false
      properties:
        width:
          type: integer
          minimum: 1
          maximum: 8192
          default: 512
          description: Pixels; width x height at most 4096 x 4096 (configurable).
        height:
          type: integer
          minimum: 1
          maximum: 8192
          default: 512
          description: Pixels.
        fov_y:
          type: number
          exclusiveMinimum: 0
          maximum: 360
          description: >-
            Vertical field of view in degrees, below 179 for perspective. Default: the scene
            camera's when its pose is used, else 90. Fisheye: the angle across the image's
            height, up to 360 (default 180). Equirect: unused.
        format:
          type: string
          enum: [png, exr]
          default: png
          description: png (8-bit sRGB) or exr (linear half-float RGB).
        projection:
          type: string
          enum: [perspective, equirect, fisheye]
          default: perspective
          description: >-
            perspective: a pinhole camera. equirect: the whole observer sky, longitude across,
            the image centre along the camera's view direction; width must be twice height (a
            given width alone sets height = width / 2; neither: 1024 x 512). fisheye:
            equidistant (angle from the axis proportional to the distance from the centre).
        exposure:
          type: number
          minimum: -64
          maximum: 64
          default: 0
          description: PNG only. Radiance is multiplied by 2^exposure before tone mapping.
        tonemap:
          type: string
          enum: [clamp, reinhard, aces]
          default: clamp
          description: >-
            PNG only: clamp to [0, 1], Reinhard (c / (1 + c)) or the ACES filmic fit
            (Narkowicz). EXR stays linear and unclamped.
        doppler_channel:
          type: boolean
          default: false
          description: >-
            EXR only: a fifth channel "D" (32-bit float) with each pixel's Doppler factor
            D = 1 / (gamma (1 - beta . n')) for its viewing direction n'.
        png_level:
          type: integer
          minimum: 0
          maximum: 9
          default: 1
          description: >-
            PNG only: the zlib compression level; 1 (the default) encodes several times faster
            than 6, 9 gives the smallest files, 0 stores uncompressed.
        exr_compression:
          type: string
          enum: [none, rle, zip, zips, piz, pxr24, b44, b44a, dwaa, dwab]
          default: zip
          description: >-
            EXR only: the OpenEXR compression (lossless: none, rle, zip, zips, piz; lossy:
            pxr24, b44, b44a, dwaa, dwab).

    Render:
      description: How to render.
      type: object
      additionalProperties: false
      properties:
        method:
          type: string
          enum: [sphere, cubemap, exact, polygon, plain]
          default: sphere
          description: >-
            sphere: Weiskopf's texture-based method (six cube faces, an aberration-mapped
            sphere). cubemap: the same sphere with rest-frame directions as cube-map texture
            coordinates. exact: per-pixel inverse aberration into a mipmapped cube map (the
            reference; no tessellation error). polygon: each scene vertex aberrated, the mesh
            drawn directly (the baseline with straight-edge artifacts). plain: one ordinary
            perspective render without relativity.
        face_size:
          type: integer
          default: 0
          description: >-
            0: automatic per face (the 1/D rule: the power of two at which a texel covers at
            most one output pixel wherever the face is seen). Otherwise every face N x N, N in
            [16, 4096].
        tessellation:
          type: integer
          default: 0
          description: >-
            0: automatic. Method sphere with the face atlas (a perspective frame, face_size 0,
            a plain background): no sphere, each output pixel looks the atlas up through the
            exact inverse aberration map; otherwise an adaptive sphere (each face refined until
            the interpolation error is under 0.25 px). N: the paper's sphere with N x N cells on
            every face, N in [1, 512].
        effects:
          type: object
          additionalProperties: false
          description: Off by default, as in the paper. Not with method plain.
          properties:
            doppler:
              type: boolean
              default: false
              description: >-
                Colour shift by the Doppler factor D: the scene is read as lit by blackbodies at
                illuminant_k (a white surface is then seen as a blackbody at D x illuminant_k);
                a 3x3 matrix per D, identity at D = 1 (docs/design/methods-and-effects.md).
            searchlight:
              type: boolean
              default: false
              description: Radiance times D^4 (wavelength-integrated); with doppler, D^5 L(lambda D).
        polygon_subdivision:
          type: integer
          minimum: 0
          maximum: 4
          default: 0
          description: >-
            Method polygon: each triangle split into 4^n by midpoint subdivision before its
            vertices are aberrated (smaller triangles bend closer to the true image). Other
            methods, with scene.motions: the triangles of moving bodies split so, before their
            vertices are moved to their retarded places. Otherwise refused (422).
        sky_reuse:
          type: boolean
          default: false
          description: >-
            Keep the rest-frame sky this frame renders and reuse it: the render worker holds the
            tiles of the sky (a fixed grid on each cube face, each at a power-of-two resolution)
            and a later frame with the same scene, eye position and background renders only the
            tiles it needs that are not held at its resolution or up to twice finer; a velocity
            sweep, a look-around or a change of effects at one place then costs little more than
            the lookup. Applies to method sphere with the per-pixel atlas lookup (a perspective
            frame, automatic faces and tessellation, the scene's or a plain background); other
            frames render fresh. A place's first frame renders fresh and its second fills the
            worker's cache. Off by default: a frame that reuses is as close to the exact
            reference as a fresh one but depends on the frames before it, so the same request
            no longer gives the same bytes; sequences (sweeps, pans, β sliders, batches at one
            place) turn it on.
        illuminant_k:
          type: number
          minimum: 1000
          maximum: 40000
          default: 6500
          description: The blackbody temperature (K) the Doppler colour model reads the scene's light as.

    SceneId:
      type: string
      pattern: '^sha256:[0-9a-f]{64}$'
      description: '"sha256:" followed by 64 hex digits, as returned by POST /v1/scenes.'
      examples:
        - sha256:0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef

    Background:
      description: >-
        What the sky shows behind the scene, in its rest frame; exactly one member. Absent: the
        scene's own background colour.
      oneOf:
        - type: object
          additionalProperties: false
          required: [color]
          properties:
            color:
              $ref: '#/components/schemas/Vec3'
              description: Linear RGB, non-negative.
        - type: object
          additionalProperties: false
          required: [environment]
          properties:
            environment:
              type: string
              description: >-
                Multipart: the filename of an uploaded part holding an equirectangular image
                (PNG/JPEG as sRGB, EXR/HDR as linear; longitude across, the centre toward world
                -Z, +Y up), at most 8192 x 4096 pixels.
        - type: object
          additionalProperties: false
          required: [environment_base64]
          properties:
            environment_base64:
              type: string
              contentEncoding: base64
              description: The same environment image in standard base64 (JSON bodies).
        - type: object
          additionalProperties: false
          required: [stars]
          properties:
            stars:
              type: object
              additionalProperties: false
              description: >-
                A procedural star field: points at infinity, blackbodies of 2500-12000 K, so
                aberration, Doppler and searchlight show on them.
              properties:
                count: {type: integer, minimum: 0, maximum: 1000000, default: 4000}
                seed: {type: integer, minimum: 0, default: 1}
                brightness: {type: number, minimum: 0, maximum: 1000000, default: 1}

    Scene:
      description: >-
        Where the scene comes from; exactly one of id, glb_base64 and gltf, optionally with
        `background` and `motions` (which alone keep the built-in box room, whose nodes are
        named like its meshes: "box-red", "wall-far", ...). Absent: the built-in box room.
        The decoded glb_base64 or serialized gltf may be at most the configured scene byte limit
        (256 MiB by default; 413 beyond).
      oneOf:
        - type: object
          additionalProperties: false
          required: [id]
          properties:
            id:
              $ref: '#/components/schemas/SceneId'
            background:
              $ref: '#/components/schemas/Background'
            motions:
              $ref: '#/components/schemas/Motions'
        - type: object
          additionalProperties: false
          required: [glb_base64]
          properties:
            glb_base64:
              type: string
              minLength: 1
              contentEncoding: base64
              contentMediaType: model/gltf-binary
              description: A .glb in standard base64; '=' padding optional, no whitespace.
            background:
              $ref: '#/components/schemas/Background'
            motions:
              $ref: '#/components/schemas/Motions'
        - type: object
          additionalProperties: false
          required: [gltf]
          properties:
            gltf:
              type: object
              description: >-
                A glTF 2.0 JSON document; its buffers and images must use data: URIs.
            background:
              $ref: '#/components/schemas/Background'
            motions:
              $ref: '#/components/schemas/Motions'
        - type: object
          additionalProperties: false
          minProperties: 1
          properties:
            background:
              $ref: '#/components/schemas/Background'
            motions:
              $ref: '#/components/schemas/Motions'

    SceneUpload:
      description: POST /v1/scenes as JSON; like Scene but without `id`.
      oneOf:
        - type: object
          additionalProperties: false
          required: [glb_base64]
          properties:
            glb_base64:
              type: string
              minLength: 1
              contentEncoding: base64
              contentMediaType: model/gltf-binary
        - type: object
          additionalProperties: false
          required: [gltf]
          properties:
            gltf:
              type: object

    SceneFiles:
      description: >-
        One part per scene file, each with a filename: exactly one .gltf or .glb, plus the files
        a .gltf names (by the relative names its URIs use).
      type: object
      additionalProperties:
        type: string
        contentMediaType: application/octet-stream

    RenderRequest:
      description: POST /v1/render as JSON; every member optional, unknown members are errors.
      type: object
      additionalProperties: false
      properties:
        scene:
          $ref: '#/components/schemas/Scene'
        observer:
          $ref: '#/components/schemas/Observer'
        image:
          $ref: '#/components/schemas/Image'
        render:
          $ref: '#/components/schemas/Render'

    RenderMultipart:
      description: >-
        A `request` part with the RenderRequest JSON whose `scene` holds at most `background`
        (optional: absent means every default) and the scene's files as parts with filenames (none: the built-in box
        room). Other parts are errors.
      type: object
      properties:
        request:
          $ref: '#/components/schemas/RenderRequestWithoutScene'
      propertyNames:
        pattern: '^[A-Za-z0-9._-]{1,64}$'
      additionalProperties:
        type: string
        contentMediaType: application/octet-stream

    RenderRequestWithoutScene:
      type: object
      additionalProperties: false
      properties:
        scene:
          type: object
          additionalProperties: false
          minProperties: 1
          description: Only `background` and `motions` (the scene itself comes as parts).
          properties:
            background:
              $ref: '#/components/schemas/Background'
            motions:
              $ref: '#/components/schemas/Motions'
        observer:
          $ref: '#/components/schemas/Observer'
        image:
          $ref: '#/components/schemas/Image'
        render:
          $ref: '#/components/schemas/Render'

    Frame:
      description: One listed frame; its image and render members override the batch's.
      type: object
      additionalProperties: false
      properties:
        observer:
          $ref: '#/components/schemas/Observer'
        image:
          $ref: '#/components/schemas/Image'
        render:
          $ref: '#/components/schemas/Render'

    Keyframe:
      description: >-
        A camera path keyframe. Give exactly one of orientation and look_at. Without `time`
        keyframes are equally spaced and every frame is at time 0; with it (every keyframe or
        none, strictly increasing) frames are spaced in world time and report the observer's
        proper time.
      type: object
      additionalProperties: false
      required: [position]
      oneOf:
        - required: [orientation]
        - required: [look_at]
      properties:
        position:
          $ref: '#/components/schemas/Vec3'
        orientation:
          $ref: '#/components/schemas/Quaternion'
        look_at:
          $ref: '#/components/schemas/Vec3'
        up:
          $ref: '#/components/schemas/Vec3'
          default: [0, 1, 0]
        velocity:
          $ref: '#/components/schemas/Vec3'
          default: [0, 0, 0]
        time:
          type: number
          minimum: -1000000000
          maximum: 1000000000
          description: >-
            World time of this keyframe (observer.time: metres of light travel), for moving
            bodies. Frames interpolate it linearly.

    Path:
      description: >-
        A camera path sampled into `frames` evenly spaced frames: the first at the first
        keyframe, the last at the last. Position is interpolated linearly, orientation by
        shortest-path slerp and velocity linearly in rapidity (atanh(|beta|) along beta's
        direction), so |beta| stays below 1. With timed keyframes each frame's record (its
        .json file, the archive's timings.json) carries `time` and `proper_time`, the
        observer's proper time since the first keyframe (the integral of dt / gamma).
      type: object
      additionalProperties: false
      required: [keyframes, frames]
      properties:
        keyframes:
          type: array
          minItems: 1
          items:
            $ref: '#/components/schemas/Keyframe'
        frames:
          type: integer
          minimum: 1
          maximum: 10000
          description: Number of frames (at most the configured limit, 10000 by default).
        spacing:
          type: string
          enum: [time, proper_time]
          default: time
          description: >-
            How frames are spaced along a timed path: evenly in world time, or evenly in the
            observer's proper time (needs keyframes with `time`).

    BatchRequest:
      description: >-
        POST /v1/batches as JSON: exactly one of `frames` and `path`. `image` and `render` are
        shared by every frame (a listed frame may override them).
      type: object
      additionalProperties: false
      properties:
        scene:
          $ref: '#/components/schemas/Scene'
        image:
          $ref: '#/components/schemas/Image'
        render:
          $ref: '#/components/schemas/Render'
        frames:
          type: array
          minItems: 1
          maxItems: 10000
          items:
            $ref: '#/components/schemas/Frame'
        path:
          $ref: '#/components/schemas/Path'
      oneOf:
        - required: [frames]
        - required: [path]

    BatchMultipart:
      description: >-
        A `request` part (required) with the BatchRequest JSON whose `scene` holds at most
        `background`, and the scene's
        files as parts with filenames (none: the built-in box room).
      type: object
      required: [request]
      properties:
        request:
          type: object
          description: A BatchRequest without `scene`.
      additionalProperties:
        type: string
        contentMediaType: application/octet-stream

    Timings:
      description: Stage timings in milliseconds; each GL stage is closed by glFinish.
      type: object
      properties:
        faces_render:
          type: number
          description: The six cube-face renders of the static scene.
        faces_transfer:
          type: number
          description: Copying the faces into textures (glCopyTexSubImage2D).
        sphere:
          type: number
          description: Building (when needed) and drawing the aberration sphere.
        readback:
          type: number
          description: glReadPixels.
        encode:
          type: number
          description: PNG or EXR encoding.
        total:
          type: number
          description: The render from first GL call to encoded bytes.
        queue:
          type: number
          description: Waiting for a render worker (single frames only).
        scene_load:
          type: number
          description: Loading or finding the scene (single frames only).

    TileCounts:
      description: >-
        The face atlas's tiles this frame drew (0 and 0 on paths without the atlas): rendered
        for it, and held from earlier frames by the render worker's sky cache (render.sky_reuse).
      type: object
      properties:
        sky_cache:
          type: boolean
          description: Whether the frame went through the sky cache.
        rendered:
          type: integer
        reused:
          type: integer

    View:
      description: The view actually rendered, every default resolved.
      type: object
      properties:
        position:
          $ref: '#/components/schemas/Vec3'
        orientation:
          $ref: '#/components/schemas/Quaternion'
        velocity:
          $ref: '#/components/schemas/Vec3'
        fov_y:
          type: number
          description: Degrees.

    RenderResult:
      description: POST /v1/render with Accept application/json.
      type: object
      properties:
        image_base64:
          type: string
          contentEncoding: base64
        format:
          type: string
          enum: [png, exr]
        content_type:
          type: string
          enum: [image/png, image/x-exr]
        width:
          type: integer
        height:
          type: integer
        face_size:
          type: integer
          description: >-
            Texels per edge of the largest face rendered. With automatic faces and the face
            atlas, the atlas's longer edge: its tiles hold only the seen parts of faces at their
            power-of-two levels, so the atlas itself need not be a power of two.
        tessellation:
          type: integer
          description: The sphere's largest cell count per face edge (0 when no sphere was drawn).
        tiles:
          $ref: '#/components/schemas/TileCounts'
        scene:
          type: string
          description: The scene's identity ("sha256:..." or "builtin:box-room").
        timings:
          $ref: '#/components/schemas/Timings'
        view:
          $ref: '#/components/schemas/View'

    SceneSummary:
      type: object
      properties:
        id:
          $ref: '#/components/schemas/SceneId'
        bytes:
          type: integer
          description: Total size of the scene's files.
        nodes:
          type: integer
        meshes:
          type: integer
        triangles:
          type: integer
        materials:
          type: integer
        textures:
          type: integer
        memory_bytes:
          type: integer
          description: Approximate resident size of the loaded scene.

    BatchCreated:
      type: object
      properties:
        id:
          type: string
        state:
          const: queued
        frames_total:
          type: integer

    BatchStatus:
      type: object
      properties:
        id:
          type: string
        state:
          type: string
          enum: [queued, running, done, failed, cancelled]
        frames_done:
          type: integer
        frames_total:
          type: integer
        timings:
          $ref: '#/components/schemas/Timings'
          description: Summed over finished frames (without queue and scene_load).
        tiles:
          $ref: '#/components/schemas/TileCounts'
          description: Summed over finished frames.
        error:
          type: string
          description: Why the batch failed (state failed only).

    Info:
      type: object
      properties:
        service:
          type: string
        version:
          type: string
        renderer:
          type: object
          description: >-
            The render workers' GL context: backend, EGL device, GL vendor, renderer and
            version, and the Mesa release loaded (empty when the driver is not Mesa); the same
            labels are on the terrell_build_info metric.
          properties:
            backend:
              type: string
            device:
              type: string
            gl_vendor:
              type: string
            gl_renderer:
              type: string
            gl_version:
              type: string
            glsl_version:
              type: string
            mesa_version:
              type: string
              examples: ['25.0.7-2~bpo12+1']
            workers:
              type: integer
            workers_ready:
              type: integer
            queue_capacity:
              type: integer
        ready:
          type: boolean
        not_ready_reason:
          type: string
        methods:
          type: array
          items:
            type: string
        formats:
          type: array
          items:
            type: string
        limits:
          type: object
        batches:
          type: string
        auth:
          type: object
          description: Whether the API and /metrics need a bearer token.
          properties:
            api:
              enum: [bearer, open]
            metrics:
              enum: [bearer, open]

    Problem:
      description: RFC 9457 problem details.
      type: object
      required: [type, title, status, detail]
      properties:
        type:
          type: string
          format: uri-reference
          description: >-
            The problem type: /problems/<error-code> (malformed-request, invalid-argument,
            invalid-scene, unsupported, limit-exceeded, not-found, too-large,
            unsupported-media, overloaded, deadline-exceeded, unavailable, io, gl, internal),
            or about:blank for plain HTTP errors (405, ...).
        title:
          type: string
          description: Short, the same for every problem of the type.
        status:
          type: integer
          description: The HTTP status.
        detail:
          type: string
          description: This occurrence, human-readable.
        field:
          type: string
          description: >-
            The offending field's JSON path (e.g. observer.velocity[1]); absent when none.
        instance:
          type: string
          description: This occurrence, as urn:terrell:request:<X-Request-Id>.
