openapi: 3.0.3
info:
  title: Tessera
  version: "1"
  description: >
    The REST form of the Tessera control API (api/tessera/v1/service.proto).
    Bodies are the protobuf JSON mapping of the messages named; unknown fields
    are rejected. Every operation is also served at
    `POST /tessera.v1.<Service>/<Method>` (the Connect protocol's unary JSON
    form; both frame paths are GetFrame there), with the path and query
    parameters as fields of the body; it answers 200 on success. 64-bit
    integers are JSON strings, as the mapping says.
paths:
  /healthz:
    get:
      operationId: Health
      summary: Serving when the control loop answers.
      responses:
        "200":
          description: serving
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: {type: string, enum: [serving]}
        "503": {$ref: "#/components/responses/Error"}
  /metrics:
    get:
      operationId: Metrics
      summary: Prometheus text of sessions, frames, frame times, pipes and HTTP responses.
      responses:
        "200":
          description: Prometheus text exposition format 0.0.4
          content:
            text/plain:
              schema: {type: string}
        "503": {$ref: "#/components/responses/Error"}
  /v1/nodes:
    get:
      operationId: ListNodes
      summary: The nodes (worker agents), their pipes and who holds them.
      responses:
        "200":
          description: the nodes
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ListNodesResponse"}
        "503": {$ref: "#/components/responses/Error"}
  /v1/sessions:
    post:
      operationId: CreateSession
      summary: Opens a session of a config and a scene on free pipes.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/CreateSessionRequest"}
      responses:
        "201":
          description: the session, starting
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "400": {$ref: "#/components/responses/Error"}
        "409": {$ref: "#/components/responses/Error"}
    get:
      operationId: ListSessions
      summary: Every session, closed and failed ones too.
      responses:
        "200":
          description: the sessions
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ListSessionsResponse"}
  /v1/sessions/{id}:
    parameters:
      - {$ref: "#/components/parameters/Id"}
    get:
      operationId: GetSession
      responses:
        "200":
          description: the session
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "404": {$ref: "#/components/responses/Error"}
    delete:
      operationId: DeleteSession
      summary: Closes the session and frees its pipes.
      responses:
        "200":
          description: the session, closed
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "404": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/camera:
    parameters:
      - {$ref: "#/components/parameters/Id"}
    put:
      operationId: SetCamera
      summary: Moves the camera (set fields, then orbit deltas) and renders a frame with it.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/SetCameraRequest"}
      responses:
        "200":
          description: the camera now and the first frame that shows it
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SetCameraResponse"}
        "400": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/frame.png:
    parameters:
      - {$ref: "#/components/parameters/Id"}
      - {$ref: "#/components/parameters/After"}
      - {$ref: "#/components/parameters/TimeoutMs"}
    get:
      operationId: GetFramePng
      summary: The latest final image as PNG; with `after`, the first newer than it.
      responses:
        "200": {$ref: "#/components/responses/Frame"}
        "400": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
        "504": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/frame.jpg:
    parameters:
      - {$ref: "#/components/parameters/Id"}
      - {$ref: "#/components/parameters/After"}
      - {$ref: "#/components/parameters/TimeoutMs"}
      - name: quality
        in: query
        schema: {type: integer, minimum: 1, maximum: 100}
    get:
      operationId: GetFrameJpeg
      summary: The latest final image as JPEG; with `after`, the first newer than it.
      responses:
        "200": {$ref: "#/components/responses/Frame"}
        "400": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
        "504": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/stats:
    parameters:
      - {$ref: "#/components/parameters/Id"}
    get:
      operationId: GetStats
      summary: The statistics of the session's last frames.
      responses:
        "200":
          description: statistics
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SessionStats"}
        "404": {$ref: "#/components/responses/Error"}
components:
  parameters:
    Id:
      name: id
      in: path
      required: true
      schema: {type: string}
      example: s1
    After:
      name: after
      in: query
      description: wait for a frame newer than this one
      schema: {type: integer, minimum: 0, maximum: 18446744073709551615}
    TimeoutMs:
      name: timeout_ms
      in: query
      description: how long to wait for the frame; 0 or unset waits 10000 ms, at most 60000
      schema: {type: integer, minimum: 0, maximum: 4294967295}
  responses:
    Error:
      description: an error with its gRPC code name
      content:
        application/json:
          schema: {$ref: "#/components/schemas/Error"}
    Frame:
      description: the encoded image
      headers:
        Tessera-Frame:
          description: the frame's number
          schema: {type: integer}
      content:
        image/png:
          schema: {type: string, format: binary}
        image/jpeg:
          schema: {type: string, format: binary}
  schemas:
    Error:
      type: object
      required: [code, message]
      properties:
        code:
          type: string
          enum: [invalid_argument, failed_precondition, unauthenticated, permission_denied,
                 not_found, already_exists, aborted, resource_exhausted, deadline_exceeded,
                 unimplemented, unavailable, internal]
        message: {type: string}
        field: {type: string, description: the request field at fault}
    Vec3:
      type: object
      additionalProperties: false
      properties:
        x: {type: number}
        y: {type: number}
        z: {type: number}
    CameraSpec:
      type: object
      properties:
        position: {$ref: "#/components/schemas/Vec3"}
        focal_point: {$ref: "#/components/schemas/Vec3"}
        view_up: {$ref: "#/components/schemas/Vec3"}
    NodePipe:
      type: object
      properties:
        index: {type: integer}
        backend: {type: string}
        gl_renderer: {type: string}
        state: {type: string, enum: [free, busy]}
        holder: {type: string}
    NodeInfo:
      type: object
      properties:
        id: {type: string}
        name: {type: string}
        host: {type: string}
        state: {type: string, enum: [alive, lost]}
        last_seen_ms_ago: {type: string}
        pipes:
          type: array
          items: {$ref: "#/components/schemas/NodePipe"}
    ListNodesResponse:
      type: object
      properties:
        nodes:
          type: array
          items: {$ref: "#/components/schemas/NodeInfo"}
    CreateSessionRequest:
      type: object
      additionalProperties: false
      description: exactly one of config and config_text, and one of scene and scene_inline
      properties:
        config: {type: string, description: a sample config's name, as 2D-2}
        config_text: {type: string, description: the .eqc text}
        scene: {type: string, description: a sample scene's name, as sphere}
        scene_inline: {type: string, description: the scene's JSON text}
        width: {type: integer, minimum: 0, maximum: 4294967295}
        height: {type: integer, minimum: 0, maximum: 4294967295}
        codec: {type: string, description: output frames' color codec, as lz4 or jpeg:90}
        latency: {type: integer, minimum: 0, maximum: 4294967295}
        continuous: {type: boolean}
        camera: {type: string, description: a camera preset of the scene}
    Session:
      type: object
      properties:
        id: {type: string}
        state: {type: string, enum: [starting, running, failed, closed]}
        error: {type: string}
        frames_done: {type: string}
        latency: {type: integer}
        nodes:
          type: array
          items: {type: string}
        frames_per_second: {type: number}
    ListSessionsResponse:
      type: object
      properties:
        sessions:
          type: array
          items: {$ref: "#/components/schemas/Session"}
    SetCameraRequest:
      type: object
      additionalProperties: false
      properties:
        position: {$ref: "#/components/schemas/Vec3"}
        focal_point: {$ref: "#/components/schemas/Vec3"}
        view_up: {$ref: "#/components/schemas/Vec3"}
        azimuth: {type: number, description: degrees about the view up}
        elevation: {type: number, description: degrees about the axis to the right}
        zoom: {type: number, exclusiveMinimum: true, minimum: 0, description: divides the distance to the focal point}
    SetCameraResponse:
      type: object
      properties:
        id: {type: string}
        camera: {$ref: "#/components/schemas/CameraSpec"}
        frame: {type: string, description: the first frame that shows this camera}
    SessionStats:
      type: object
      properties:
        id: {type: string}
        frames_done: {type: string}
        frames_per_second: {type: number}
        frames:
          type: array
          items:
            type: object
            description: a FrameReportSummary (api/tessera/v1/session.proto)
