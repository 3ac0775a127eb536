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
    integers are JSON strings, as the mapping says. Every path under /v1
    needs `Authorization: Bearer <token>`: an application's API key (it sees
    and changes its own sessions and reservations; another's answer 404) or
    the admin token (which sees all, and alone creates applications).
security:
  - bearer: []
paths:
  /healthz:
    get:
      operationId: Health
      security: []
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
      description: >-
        The admin token or the server's --metrics-token only; an
        application's key is refused (403).
      responses:
        "200":
          description: Prometheus text exposition format 0.0.4
          content:
            text/plain:
              schema: {type: string}
        "401": {$ref: "#/components/responses/Error"}
        "403": {$ref: "#/components/responses/Error"}
        "503": {$ref: "#/components/responses/Error"}
  /v1/applications:
    post:
      operationId: CreateApplication
      summary: "Creates an application and its API key (admin only); the key is shown this once."
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/CreateApplicationRequest"}
      responses:
        "201":
          description: the application, with its api_key
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Application"}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Error"}
        "403": {$ref: "#/components/responses/Error"}
        "409": {$ref: "#/components/responses/Error"}
    get:
      operationId: ListApplications
      summary: Every application, without keys (admin only).
      responses:
        "200":
          description: the applications
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ListApplicationsResponse"}
        "401": {$ref: "#/components/responses/Error"}
        "403": {$ref: "#/components/responses/Error"}
  /v1/reservations:
    post:
      operationId: CreateReservation
      summary: Reserves a number of pipes, or named pipes, from start to end.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/CreateReservationRequest"}
      responses:
        "201":
          description: the reservation
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Reservation"}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Error"}
        "409":
          description: it conflicts; the message names the conflicting reservation
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Error"}
    get:
      operationId: ListReservations
      summary: "The caller's reservations not yet ended (the admin sees all)."
      responses:
        "200":
          description: the reservations
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ListReservationsResponse"}
        "401": {$ref: "#/components/responses/Error"}
  /v1/reservations/{id}:
    parameters:
      - {$ref: "#/components/parameters/Id"}
    delete:
      operationId: DeleteReservation
      summary: "Ends the reservation now; its sessions go on, on pipes no longer withheld."
      responses:
        "200":
          description: the reservation as it was
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Reservation"}
        "401": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
  /v1/nodes:
    get:
      operationId: ListNodes
      summary: The nodes (worker agents), their pipes and who holds them.
      responses:
        "401": {$ref: "#/components/responses/Error"}
        "200":
          description: the nodes
          content:
            application/json:
              schema: {$ref: "#/components/schemas/ListNodesResponse"}
        "503": {$ref: "#/components/responses/Error"}
  /v1/sessions:
    post:
      operationId: CreateSession
      summary: >
        Opens a session of a config and a scene on free pipes (or the
        application's reserved ones); with `wait`, queues it while they are not.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/CreateSessionRequest"}
      responses:
        "401": {$ref: "#/components/responses/Error"}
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
        "401": {$ref: "#/components/responses/Error"}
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
        "401": {$ref: "#/components/responses/Error"}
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
        "401": {$ref: "#/components/responses/Error"}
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
        "401": {$ref: "#/components/responses/Error"}
        "200":
          description: the camera now and the first frame that shows it
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SetCameraResponse"}
        "400": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/frames:
    parameters:
      - {$ref: "#/components/parameters/Id"}
    post:
      operationId: RenderFrames
      summary: An on-demand session renders `count` more frames, its camera unchanged.
      requestBody:
        content:
          application/json:
            schema:
              type: object
              additionalProperties: false
              properties:
                count: {type: integer, minimum: 1, maximum: 1000}
      responses:
        "401": {$ref: "#/components/responses/Error"}
        "200":
          description: the session
          content:
            application/json:
              schema: {$ref: "#/components/schemas/Session"}
        "400": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
        "409": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/frame.png:
    parameters:
      - {$ref: "#/components/parameters/Id"}
      - {$ref: "#/components/parameters/After"}
      - {$ref: "#/components/parameters/TimeoutMs"}
      - {$ref: "#/components/parameters/Destination"}
    get:
      operationId: GetFramePng
      summary: The latest final image as PNG; with `after`, the first newer than it.
      responses:
        "401": {$ref: "#/components/responses/Error"}
        "200": {$ref: "#/components/responses/Frame"}
        "400": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
        "504": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/frame.jpg:
    parameters:
      - {$ref: "#/components/parameters/Id"}
      - {$ref: "#/components/parameters/After"}
      - {$ref: "#/components/parameters/TimeoutMs"}
      - {$ref: "#/components/parameters/Destination"}
      - name: quality
        in: query
        schema: {type: integer, minimum: 1, maximum: 100}
    get:
      operationId: GetFrameJpeg
      summary: The latest final image as JPEG; with `after`, the first newer than it.
      responses:
        "401": {$ref: "#/components/responses/Error"}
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
        "401": {$ref: "#/components/responses/Error"}
        "200":
          description: statistics
          content:
            application/json:
              schema: {$ref: "#/components/schemas/SessionStats"}
        "404": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/ws:
    parameters:
      - {$ref: "#/components/parameters/Id"}
    get:
      operationId: StreamWebSocket
      summary: >
        WebSocket of the session's frames: binary messages of a 4-byte
        big-endian length, that many bytes of JSON {frame, width, height,
        format, still} and the image; text messages in {"ack":N} once frame
        N is drawn, {"camera":{...SetCameraRequest fields...}} and
        {"quality":{"interactive":"jpeg:60/2","still":"png"}}. Acks pace
        every viewer: at most one frame is unacknowledged, the newest frame
        waits for the ack (replacing older ones), and a frame not
        acknowledged within a second counts as acknowledged, so a client
        that never acks gets about a frame a second. A continuous session
        renders no faster than its fastest viewer acknowledges. The key
        may come as the access_token query parameter (only the two stream
        routes take it). A client more than 64 messages behind is closed
        with 1008.
      responses:
        "101": {description: switching to the WebSocket protocol}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
  /v1/sessions/{id}/stream.mjpeg:
    parameters:
      - {$ref: "#/components/parameters/Id"}
      - name: quality
        in: query
        schema: {type: integer, minimum: 1, maximum: 100}
      - name: half
        in: query
        schema: {type: boolean}
    get:
      operationId: StreamMjpeg
      summary: The session's frames as multipart/x-mixed-replace JPEG parts, newest first for a slow client.
      responses:
        "200":
          description: parts, each with Content-Type, Content-Length and Tessera-Frame
          content:
            multipart/x-mixed-replace:
              schema: {type: string, format: binary}
        "400": {$ref: "#/components/responses/Error"}
        "401": {$ref: "#/components/responses/Error"}
        "404": {$ref: "#/components/responses/Error"}
  /v1/samples:
    get:
      operationId: ListSamples
      summary: The sample configs and scenes a session may name.
      responses:
        "200":
          description: their names
          content:
            application/json:
              schema:
                type: object
                properties:
                  configs: {type: array, items: {type: string}}
                  scenes: {type: array, items: {type: string}}
        "401": {$ref: "#/components/responses/Error"}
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
    Destination:
      name: destination
      in: query
      description: which destination channel's frame (an index into the plan's destinations); 0 by default
      schema: {type: integer, minimum: 0, maximum: 2147483647}
    TimeoutMs:
      name: timeout_ms
      in: query
      description: how long to wait for the frame; 0 or unset waits 10000 ms, at most 60000 (400 beyond)
      schema: {type: integer, minimum: 0, maximum: 60000}
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: an application's API key (tsk_...) or the admin token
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
    Timestamp:
      type: string
      format: date-time
      description: RFC 3339, as 2026-12-13T17:00:00Z
    CreateApplicationRequest:
      type: object
      additionalProperties: false
      required: [name]
      properties:
        name: {type: string, pattern: "^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$"}
    Application:
      type: object
      properties:
        id: {type: string}
        name: {type: string}
        api_key: {type: string, description: only in the answer that creates it}
        created: {$ref: "#/components/schemas/Timestamp"}
    ListApplicationsResponse:
      type: object
      properties:
        applications:
          type: array
          items: {$ref: "#/components/schemas/Application"}
    CreateReservationRequest:
      type: object
      additionalProperties: false
      description: exactly one of pipes and pipe_ids
      required: [end]
      properties:
        pipes: {type: integer, minimum: 1, description: this many pipes, whichever are free}
        pipe_ids:
          type: array
          items: {type: string, description: "NODE_NAME/INDEX"}
        start: {$ref: "#/components/schemas/Timestamp"}
        end: {$ref: "#/components/schemas/Timestamp"}
        lend: {$ref: "#/components/schemas/Lend"}
    Lend:
      type: string
      enum: [LEND_UNSPECIFIED, LEND_NONE, LEND_UNTIL_NEEDED, LEND_NEVER_MIND]
      description: "what the pipes its application's sessions leave idle serve: nothing else (LEND_NONE, unset), other applications' sessions until a session of its own needs them (LEND_UNTIL_NEEDED), or for the rest of the window (LEND_NEVER_MIND)"
    Reservation:
      type: object
      properties:
        id: {type: string}
        application: {type: string}
        pipes: {type: integer}
        pipe_ids:
          type: array
          items: {type: string}
        start: {$ref: "#/components/schemas/Timestamp"}
        end: {$ref: "#/components/schemas/Timestamp"}
        state: {type: string, enum: [pending, active]}
        sessions:
          type: array
          items: {type: string}
        displaces: {type: integer, description: "other applications' sessions that hand pipes over at its start, as things stand"}
        lend: {$ref: "#/components/schemas/Lend"}
        guaranteed: {type: boolean, description: "it will have all its pipes at its start, as the alive nodes stand"}
        shortfall: {type: string, description: "where not guaranteed: what it lacks"}
        lent: {type: integer, description: "other applications' sessions on its idle pipes now"}
    ListReservationsResponse:
      type: object
      properties:
        reservations:
          type: array
          items: {$ref: "#/components/schemas/Reservation"}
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
        sharers:
          type: array
          description: the other sessions on it, taking turns, when its holder shares it
          items: {type: string}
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
        width: {type: integer, minimum: 0, maximum: 16384}
        height: {type: integer, minimum: 0, maximum: 16384}
        codec: {type: string, description: output frames' color codec, as lz4 or jpeg:90}
        latency: {type: integer, minimum: 0, maximum: 8, description: frames under way beyond the current one; at most 8}
        depth_codec: {type: string, description: "output frames' depth codec, as raw or depth24+lz4"}
        orbit_degrees_per_frame: {type: number, description: "continuous: degrees the camera orbits per frame"}
        continuous: {type: boolean}
        camera: {type: string, description: a camera preset of the scene}
        reservation: {type: string, description: admit it on this reservation's pipes}
        wait: {type: boolean, description: "pipes not free: queue it instead of answering 409"}
        require_until_after: {$ref: "#/components/schemas/Timestamp"}
        share_pipes: {type: boolean, description: "its pipes may serve other sessions that share theirs, and it may be placed on theirs (free pipes first); frames on a shared pipe take turns"}
        interactive:
          type: object
          additionalProperties: false
          description: "what frames are drawn at while the camera moves (an orbit, or camera moves less than still_after_ms apart); once it rests, one frame at full quality follows, the still. Unset: every frame at full quality; a knob 0 or unset: that part at full quality"
          properties:
            resolution_scale: {type: number, description: "0, or 0.1 to 1: the fraction of each window's width and height drawn"}
            lod: {type: number, description: "0, or 0.001 to 1: about this fraction of each mesh's triangles drawn, decimated once when the scene loads"}
            sample_distance_scale: {type: number, description: "0, or 1 to 16: volumes sampled this many times farther apart"}
            effects: {type: boolean, description: "shadows, ambient occlusion, FXAA and depth peeling stay on while moving"}
            still_after_ms: {type: integer, minimum: 0, maximum: 10000, description: "the rest before the still; 0: 300"}
    Session:
      type: object
      properties:
        id: {type: string}
        state: {type: string, enum: [queued, starting, running, failed, closed]}
        error: {type: string}
        frames_done: {type: string}
        latency: {type: integer}
        nodes:
          type: array
          items: {type: string}
        frames_per_second: {type: number}
        application: {type: string}
        reservation: {type: string}
        config: {type: string}
        share_pipes: {type: boolean}
        until: {$ref: "#/components/schemas/Timestamp"}
        borrowed_from: {type: string, description: "the reservation of another application whose idle pipes it runs on"}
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
        zoom: {type: number, minimum: 0.000001, maximum: 1000000, description: "divides the distance to the focal point; the result stays from 1e-12 to 1e12 from it"}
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
