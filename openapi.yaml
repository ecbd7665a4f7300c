openapi: 3.0.3
info:
  title: filament simulation service
  version: 0.1.0
  description: |
    HTTP service in front of the `filament` simulator: a driven elastic
    filament (the "one-armed swimmer" of Cosentino Lagomarsino, Capuani and
    Lowe) in a low Reynolds number fluid. A lab submits a job or a sweep of
    jobs, polls it (or watches its event stream) and reads the cycle
    averages as JSON or CSV.

    **Units** (docs/model.md): filament length L = 1, bending stiffness
    k = 1, transverse drag per unit length xi_perp = 1. The angular frequency
    is omega = Sp^4 and the period T = 2 pi / Sp^4. Times are in units of
    xi_perp L^4 / k, lengths in L, forces in k / L^2, torques in k / L,
    powers in k^2 / (xi_perp L^5). Velocities are in filament lengths per
    cycle (the centroid's displacement over one period divided by L),
    negative towards the driven end. Angles named `*_deg` are in degrees,
    other angles in radians.

    **Conventions.** JSON in and out, field names in snake_case. Unknown
    query parameters are rejected (400 `invalid_parameter`). Outputs
    never contain `null`: a field that does not apply is left out. Inputs
    reject unknown fields by name (422 `unknown_field`). Output objects may
    gain fields in later versions; clients must ignore fields they do not
    know. Long work is asynchronous: a POST answers 202 with a `Location`
    header naming the new resource, which is then polled.

    **Errors** always have the shape
    `{"error": {"code": "...", "message": "...", "field": "..."}}`
    (`field` only when one input field or query parameter is at fault):

    | status | code | when |
    |---|---|---|
    | 400 | `invalid_json` | the body is not syntactically valid JSON, or has anything but whitespace after its first value (the message says where: line and column) |
    | 400 | `invalid_parameter` | a query parameter is missing, unparsable or not an allowed value, or the `Idempotency-Key` header is not 1 to 255 visible ASCII characters |
    | 401 | `unauthorized` | the service requires a bearer token and none or a wrong one was sent |
    | 404 | `not_found` | no such route, job or sweep |
    | 405 | `method_not_allowed` | the route exists but not with this method |
    | 409 | `conflict` | the request conflicts with the resource's state (cancel after the end; delete while queued or running, or of a sweep's point) |
    | 413 | `payload_too_large` | the body is above the service's size limit (1 MiB by default) |
    | 422 | `invalid_field` | a spec field is missing, has the wrong JSON type or broke a rule (range, combination); `field` names it |
    | 422 | `unknown_field` | the spec has a field the service does not know; `field` names it |
    | 422 | `too_many_points` | a sweep expands to more points than the service accepts (2000 by default) |
    | 422 | `too_costly` | a job's (or a sweep point's) estimated cost beads x steps_per_cycle x cycles is above the service's cap (`--max-cost`, 1e11 by default); `field` is `beads` (`base.beads` in a sweep) |
    | 422 | `idempotency_mismatch` | the `Idempotency-Key` was sent before with another body; `field` is `Idempotency-Key` |
    | 429 | `queue_full` | the job queue is full; retry after `Retry-After` seconds |
    | 503 | `unavailable` | the service cannot serve the request now: the store is unavailable (a shared PostgreSQL that is down or unreachable: answered within a few seconds, and the service recovers by itself once the database is back), or it is shutting down (a submission while it drains, with `Retry-After`) |

    **Limits** (flags of `filament serve`, defaults in brackets): body size
    (`--max-body-bytes`, 1 MiB), points per sweep (`--max-sweep-points`,
    2000), jobs waiting (`--max-queue`, 10000), estimated cost per job or
    sweep point (`--max-cost`, 1e11 bead-steps), time-series samples
    `samples_per_cycle` x `cycles` (`--max-samples`, 1e6; 422 naming
    `outputs.time_series.samples_per_cycle`).

    **Access.** The service binds loopback by default. Started with a token
    (`--token` or `FILAMENT_TOKEN`), every route but /healthz and /readyz needs
    `Authorization: Bearer TOKEN` (401 `unauthorized` with
    `WWW-Authenticate: Bearer` otherwise). CORS is off unless origins are
    given (`--cors-origin`).

    **The browser page** (`/`, `/sweeps/{id}`, `/jobs/{id}` and the
    scripts and styles under `/assets/`) is HTML for people, not part of
    this API, and not listed here: it holds no data, needs no token (it
    prompts for one and sends it on its calls to this API), and is a
    client of the operations below.
  license:
    name: MIT
servers:
  - url: http://127.0.0.1:8080
    description: default address of `filament serve`
tags:
  - name: service
    description: health and metrics
  - name: jobs
    description: single simulation runs
  - name: sweeps
    description: grids of jobs over Sp, amplitude, drag ratio or end angle
  - name: theory
    description: exact small-amplitude linear theory (synchronous)
security:
  - {}
  - bearerAuth: []
paths:
  /healthz:
    get:
      tags: [service]
      operationId: healthz
      summary: Liveness check.
      security:
        - {}
      responses:
        '200':
          description: The service is up.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
              example:
                status: ok
                version: 0.1.0
                commit: 1a2b3c4
  /readyz:
    get:
      tags: [service]
      operationId: readyz
      summary: Readiness check (for a load balancer or a container HEALTHCHECK).
      description: |
        200 while the job store answers a cheap round-trip (a `SELECT 1` on
        PostgreSQL, a read transaction on redb) within 2 s; 503 with
        `Retry-After` while it cannot (PostgreSQL down or unreachable) or
        while the process drains on SIGTERM. `/healthz` stays liveness: it
        answers 200 while the process runs, whatever the store. Needs no
        token, like /healthz.
      security:
        - {}
      responses:
        '200':
          description: The store answers; the service takes work.
          content:
            application/json:
              schema:
                type: object
                required: [status]
                additionalProperties: false
                properties:
                  status:
                    type: string
                    enum: [ready]
              example:
                status: ready
        '503':
          $ref: '#/components/responses/Unavailable'
  /metrics:
    get:
      tags: [service]
      operationId: metrics
      summary: Prometheus metrics in the text exposition format.
      responses:
        '200':
          description: |
            Metrics: `filament_jobs{status="..."}` (jobs per status, a gauge),
            `filament_queue_length` (jobs waiting to run, a gauge),
            `filament_simulated_cycles_total` (drive cycles simulated since
            the process started, a counter), `filament_sweeps_total` (sweeps
            in the store), the histograms `filament_store_commit_seconds`
            (one commit of the store, its fsync included; redb: one group
            commit) and `filament_store_write_seconds` (what a caller waits
            for one write, its wait for the commit included; a submission's
            answer waits for one), `filament_build_info{version, commit}` (always 1;
            commit `unknown` when the build had none),
            `filament_http_requests_total{method, route, status}` (requests
            answered since the process started, by the matched route template
            such as `/v1/jobs/{id}`, `unmatched` for a path no route matches)
            and the histogram `filament_http_request_duration_seconds`
            (`_bucket{method, route, status, le}`, `_sum`, `_count`: time to
            the response headers).
          content:
            text/plain:
              schema:
                type: string
                description: Prometheus text exposition format (version 0.0.4).
              example: |
                # TYPE filament_jobs gauge
                filament_jobs{status="queued"} 3
                filament_jobs{status="running"} 2
                filament_jobs{status="succeeded"} 40
                filament_jobs{status="failed"} 1
                filament_jobs{status="cancelled"} 0
                # TYPE filament_queue_length gauge
                filament_queue_length 3
                # TYPE filament_simulated_cycles_total counter
                filament_simulated_cycles_total 1234
                # TYPE filament_sweeps_total gauge
                filament_sweeps_total 2
                # TYPE filament_store_commit_seconds histogram
                filament_store_commit_seconds_bucket{le="0.001"} 30
                filament_store_commit_seconds_bucket{le="+Inf"} 41
                filament_store_commit_seconds_sum 0.052
                filament_store_commit_seconds_count 41
                # TYPE filament_build_info gauge
                filament_build_info{version="0.1.0",commit="1a2b3c4"} 1
                # TYPE filament_http_requests_total counter
                filament_http_requests_total{method="GET",route="/v1/jobs/{id}",status="200"} 12
                # TYPE filament_http_request_duration_seconds histogram
                filament_http_request_duration_seconds_bucket{method="GET",route="/v1/jobs/{id}",status="200",le="0.001"} 9
                filament_http_request_duration_seconds_bucket{method="GET",route="/v1/jobs/{id}",status="200",le="+Inf"} 12
                filament_http_request_duration_seconds_sum{method="GET",route="/v1/jobs/{id}",status="200"} 0.031
                filament_http_request_duration_seconds_count{method="GET",route="/v1/jobs/{id}",status="200"} 12
        '401':
          $ref: '#/components/responses/Unauthorized'
        '503':
          $ref: '#/components/responses/Unavailable'
  /openapi.yaml:
    get:
      tags: [service]
      operationId: openapi
      summary: This contract (the openapi.yaml the server was built with).
      description: |
        Needs the bearer token when the service has one, like every route
        but /healthz.
      responses:
        '200':
          description: The OpenAPI 3 document, as YAML.
          content:
            application/yaml:
              schema:
                type: object
                description: The document (a YAML mapping; schema tools read it parsed).
                required: [openapi, info, paths]
                additionalProperties: true
        '401':
          $ref: '#/components/responses/Unauthorized'
  /v1/jobs:
    post:
      tags: [jobs]
      operationId: createJob
      summary: Submit a job.
      description: |
        Validates the spec (every rule of `JobSpec`, and the combinations the
        schema cannot express: `outputs.waveform.snapshots` and
        `outputs.time_series.samples_per_cycle` at most `steps_per_cycle`,
        `samples_per_cycle` x `cycles` at most 1e6, or less with
        `--max-samples`), checks the estimated cost beads x steps_per_cycle
        x cycles (defaults filled in) against the service's cap
        (`--max-cost`; 422 `too_costly` naming `beads`) and queues it. The
        answer is the new job, status `queued`. The body is exactly one
        JSON object: anything after it is 400 `invalid_json`, and a body
        (or an object inside it: `drive`, `outputs`, `physical`) that is not
        an object, such as an array that would be read by position, is 422
        `invalid_field` "must be a JSON object". The paper integrator's
        stability bound follows from the spec: a `steps_per_cycle` above it
        is 422 `invalid_field` on `steps_per_cycle`, the message giving the
        bound and the fewest steps per cycle that run. A spec the numerics
        still cannot run is accepted: the job then fails with an
        `error.code` such as `no_convergence`.
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/JobSpec'
            examples:
              heave:
                summary: api/job_heave.json
                value:
                  drive: {kind: heave, amplitude: 0.1}
                  sp: 4.0
                  beads: 40
                  steps_per_cycle: 100
                  cycles: 20
              torque_60deg:
                summary: api/job_torque_60deg.json
                value:
                  drive: {kind: torque, max_angle_deg: 60.0}
                  sp: 4.0
                  beads: 40
                  steps_per_cycle: 100
      responses:
        '202':
          description: Accepted and queued.
          headers:
            Location:
              $ref: '#/components/headers/JobLocation'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
              example:
                id: job-0193c1b2e4f07a3c9d2e5f6a7b8c9d01
                status: queued
                progress: {fraction: 0.0, cycles_done: 0, max_cycles: 20}
                created_at: '2024-12-13T01:20:00Z'
                spec:
                  drive: {kind: heave, amplitude: 0.1}
                  sp: 4.0
                  beads: 40
                  steps_per_cycle: 100
                  cycles: 20
        '400':
          $ref: '#/components/responses/InvalidJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '422':
          $ref: '#/components/responses/InvalidSpec'
        '429':
          $ref: '#/components/responses/QueueFull'
        '503':
          $ref: '#/components/responses/Unavailable'
    get:
      tags: [jobs]
      operationId: listJobs
      summary: List jobs (with their specs, paged).
      description: |
        Jobs in creation order (oldest first, or newest first with
        `order=newest`), at most `page_size` per page. When more remain the
        answer has `next_page_token`; pass it back as `page_token` (with the
        same `status` filter and `order`) for the next page.
        Jobs that belong to a sweep are listed too (with `sweep_id`). Each
        entry carries the job's `spec` as submitted (as GET /v1/jobs/{id}
        has it) but not its `result`.
      parameters:
        - name: status
          in: query
          required: false
          description: Only jobs with this status.
          schema:
            $ref: '#/components/schemas/Status'
        - name: order
          in: query
          required: false
          description: Which end of the creation order the list starts from.
          schema:
            type: string
            enum: [oldest, newest]
            default: oldest
        - name: page_size
          in: query
          required: false
          description: Most jobs in one page.
          schema:
            type: integer
            minimum: 1
            maximum: 1000
            default: 100
        - name: page_token
          in: query
          required: false
          description: Opaque token from a previous page's `next_page_token`.
          schema:
            type: string
      responses:
        '200':
          description: One page of jobs (each with its spec, without its result).
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
        '400':
          $ref: '#/components/responses/InvalidParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/jobs/{id}:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [jobs]
      operationId: getJob
      summary: A job, with its result once it succeeded.
      responses:
        '200':
          description: |
            The job. `result` is present when `status` is `succeeded`,
            `error` when it is `failed`.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'
    delete:
      tags: [jobs]
      operationId: deleteJob
      summary: Delete an ended job and its result.
      description: |
        Only a job that has ended (succeeded, failed or cancelled) and is
        no sweep's point: 409 `conflict` while it is queued or running
        (cancel it first), and for a sweep's point (delete the sweep,
        which takes its points with it).
      responses:
        '204':
          description: Deleted; GET /v1/jobs/{id} is 404 from now on.
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/DeleteConflict'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/jobs/{id}/cancel:
    parameters:
      - $ref: '#/components/parameters/JobId'
    post:
      tags: [jobs]
      operationId: cancelJob
      summary: Cancel a queued or running job.
      description: |
        A queued job is cancelled at once (status `cancelled`). A running
        job stops at the end of its current drive cycle: the answer is then
        either `cancelled` already, or still `running` with
        `cancel_requested: true` until the worker notices (within one cycle).
        No body is needed.
      responses:
        '200':
          description: The job after the request.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Job'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/jobs/{id}/events:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [jobs]
      operationId: jobEvents
      summary: Server-sent events of a job's progress.
      description: |
        A `text/event-stream`: events named `progress` (data: a `Progress`
        object as JSON) at short intervals while the job is queued or
        running, and a final event named `end`
        (data: the `JobSummary` as JSON) when it has succeeded, failed or
        been cancelled; the server then closes the stream. A stream opened
        on a job that has already ended sends only the `end` event.
      responses:
        '200':
          description: The event stream.
          content:
            text/event-stream:
              schema:
                type: object
                description: |
                  One server-sent event (the stream is a sequence of
                  them). `event: progress` with `data` a `Progress` as
                  JSON (see components.schemas.Progress); `event: end` with
                  `data` a `JobSummary` as JSON
                  (see components.schemas.JobSummary).
                required: [event, data]
                additionalProperties: true
                properties:
                  event:
                    type: string
                    description: Event name.
                    enum: [progress, end]
                  data:
                    type: string
                    description: JSON text of a Progress (progress) or a JobSummary (end).
              example: |
                event: progress
                data: {"fraction":0.05,"cycles_done":1,"max_cycles":20}

                event: progress
                data: {"fraction":0.1,"cycles_done":2,"max_cycles":20}

                event: end
                data: {"id":"job-0193c1b2e4f07a3c9d2e5f6a7b8c9d01","status":"succeeded","progress":{"fraction":1.0,"cycles_done":4,"max_cycles":20},"created_at":"2024-12-13T01:20:00Z","started_at":"2024-12-13T01:20:00Z","finished_at":"2024-12-13T01:20:01Z"}
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/jobs/{id}/waveform.svg:
    parameters:
      - $ref: '#/components/parameters/JobId'
    get:
      tags: [jobs]
      operationId: jobWaveformSvg
      summary: The job's stroboscopic snapshots as an SVG plot.
      description: |
        x against y of every snapshot over the last cycle, equal units on
        both axes and the height fitted to the shape, each snapshot coloured
        by its phase t / T on a sequential colour map (viridis) shown as a
        colour bar; the title names the scene. The job must have succeeded and asked for
        `outputs.waveform` (else 409 or 404). Text uses the generic
        sans-serif family only.
      responses:
        '200':
          description: The plot.
          content:
            image/svg+xml:
              schema:
                type: string
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/sweeps:
    post:
      tags: [sweeps]
      operationId: createSweep
      summary: Submit a sweep (a grid of jobs).
      description: |
        Expands `vary` over `base` into points (the Cartesian product of
        the ranges when several keys are given, in the order sp, amplitude,
        max_angle_deg, drag_ratio, radius with the last varying fastest), validates
        every point as a `JobSpec` (each point's estimated cost against the
        service's cap too: 422 `too_costly` naming `base.beads`) and queues
        one job per point. The answer is the new sweep, status `queued`, one
        row per point. An error names the sweep's field (`vary.sp`,
        `base.beads`, ...). The body, `base` and `vary` are JSON objects (a
        range may be a list of values), as for a job. A torque's range
        replaces only the base's own way of giving the torque: varying
        `amplitude` over a base that gives `max_angle_deg`, or
        `max_angle_deg` over one that gives `amplitude`, is 422
        `invalid_field` on the varied field (`vary.amplitude`), the message
        naming the base's (`base.drive.max_angle_deg`). A point whose
        paper-integrator step is above its stability bound is 422 on
        `base.steps_per_cycle`, the message naming its Sp.

        With `dry_run=true` nothing is queued: the answer is a 200 saying
        whether the sweep would be accepted and, if not, the error a
        submission would get (the `error` of the 400 or 422; the queue's
        room and a drain are not checked), so that a form can check its
        fields without a failed request. `Idempotency-Key` is ignored then.
      parameters:
        - $ref: '#/components/parameters/IdempotencyKey'
        - name: dry_run
          in: query
          required: false
          description: Only validate the sweep (answer 200 with a `SweepCheck`).
          schema:
            type: string
            enum: ['true', 'false']
            default: 'false'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SweepSpec'
            examples:
              heave_sp:
                summary: api/sweep_heave_sp.json
                value:
                  base:
                    drive: {kind: heave, amplitude: 0.01}
                    sp: 4.0
                    beads: 60
                    steps_per_cycle: 100
                    start: linear
                  vary:
                    sp: {from: 1, to: 16, steps: 8, scale: log}
              torque_60deg:
                summary: api/sweep_torque_60deg.json
                value:
                  base:
                    drive: {kind: torque, max_angle_deg: 60.0}
                    sp: 4.0
                    beads: 40
                    steps_per_cycle: 100
                  vary:
                    sp: [2, 3, 4, 6, 8]
      responses:
        '200':
          description: With `dry_run=true`, whether the sweep would be accepted.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepCheck'
        '202':
          description: Accepted; one job queued per point.
          headers:
            Location:
              $ref: '#/components/headers/SweepLocation'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Sweep'
        '400':
          $ref: '#/components/responses/InvalidJson'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '413':
          $ref: '#/components/responses/PayloadTooLarge'
        '422':
          $ref: '#/components/responses/InvalidSweep'
        '429':
          $ref: '#/components/responses/QueueFull'
        '503':
          $ref: '#/components/responses/Unavailable'
    get:
      tags: [sweeps]
      operationId: listSweeps
      summary: List sweeps (newest first, paged, without their rows).
      description: |
        Sweeps newest first, at most `page_size` per page, each with its
        derived `status` and `progress` (as GET /v1/sweeps/{id} has them)
        but not its `rows`. When more remain the answer has
        `next_page_token`; pass it back as `page_token` (with the same
        `status` filter) for the next page.
      parameters:
        - name: status
          in: query
          required: false
          description: Only sweeps with this (derived) status.
          schema:
            $ref: '#/components/schemas/Status'
        - name: page_size
          in: query
          required: false
          description: Most sweeps in one page.
          schema:
            type: integer
            minimum: 1
            maximum: 1000
            default: 100
        - name: page_token
          in: query
          required: false
          description: Opaque token from a previous page's `next_page_token`.
          schema:
            type: string
      responses:
        '200':
          description: One page of sweeps.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SweepList'
        '400':
          $ref: '#/components/responses/InvalidParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/sweeps/{id}:
    parameters:
      - $ref: '#/components/parameters/SweepId'
    get:
      tags: [sweeps]
      operationId: getSweep
      summary: A sweep and its rows, as JSON or CSV.
      description: |
        JSON by default. `?format=csv`, or `Accept: text/csv` without a
        `format` parameter, gives the rows as CSV: the header line
        `index,job_id,status,sp,amplitude,max_angle_deg,drag_ratio,velocity,velocity_x,velocity_y,axis_angle,power,efficiency,cycles_run,converged,error_code,error_message,velocity_error,power_error,efficiency_error,reported,model,radius`
        then one line per point in `index` order, with an empty cell where a
        value is absent (a point not yet succeeded has no averages and no
        error estimate; a torque given by angle has no amplitude; a heave
        has no max_angle_deg; a point run with `error_estimate: false` has
        no `*_error` nor `reported`; a local-drag point has no `radius`). `converged` is `true` or `false`.
        `error_code` and `error_message` say why a failed point failed.
        `velocity_error`, `power_error` and `efficiency_error` are the
        estimated absolute errors of the reported values (the result's
        `error_estimate.velocity`, `.power`, `.efficiency`), `reported`
        which values are reported (`raw` or `extrapolated`). A cell that
        holds a comma, a quote or a line break is quoted (RFC 4180).
      parameters:
        - name: format
          in: query
          required: false
          description: Representation of the answer.
          schema:
            type: string
            enum: [json, csv]
            default: json
      responses:
        '200':
          description: The sweep.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Sweep'
            text/csv:
              schema:
                type: string
                description: One header line, then one line per point (see above).
              example: |
                index,job_id,status,sp,amplitude,max_angle_deg,drag_ratio,velocity,velocity_x,velocity_y,axis_angle,power,efficiency,cycles_run,converged,error_code,error_message,velocity_error,power_error,efficiency_error,reported,model,radius
                0,job-0193c1b2e4f17b4d8e3f6a7b8c9d0e13,succeeded,2,,60,1.5,-0.06369,-0.03845,-0.05094,0.9345,9.564,0.000753,9,true,,,2.1e-5,0.004,3e-7,extrapolated,local,
                1,job-0193c1b2e4f17b4d8e3f6a7b8c9d0e14,failed,3,,60,1.5,,,,,,,,,no_convergence,nonlinear solve did not converge at t = 7.575213767336499e-5 after 16 iterations (last correction 7.935643530977259e-2),,,,,local,
                2,job-0193c1b2e4f17b4d8e3f6a7b8c9d0e15,queued,4,,60,1.5,,,,,,,,,,,,,,,local,
        '400':
          $ref: '#/components/responses/InvalidParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'
    delete:
      tags: [sweeps]
      operationId: deleteSweep
      summary: Delete a sweep whose points have all ended, with its points.
      description: |
        The sweep and every point's job go in one transaction. 409
        `conflict` while a point is queued or running (cancel the sweep
        first).
      responses:
        '204':
          description: Deleted, with its points' jobs.
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/DeleteConflict'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/sweeps/{id}/cancel:
    parameters:
      - $ref: '#/components/parameters/SweepId'
    post:
      tags: [sweeps]
      operationId: cancelSweep
      summary: Cancel every point of a sweep that has not ended.
      description: |
        Queued points are cancelled at once, running points at the end of
        their current cycle (as for a job cancel); points that already ended
        keep their results. No body is needed.
      responses:
        '200':
          description: The sweep after the request.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Sweep'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '409':
          $ref: '#/components/responses/Conflict'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/sweeps/{id}/events:
    parameters:
      - $ref: '#/components/parameters/SweepId'
    get:
      tags: [sweeps]
      operationId: sweepEvents
      summary: Server-sent events of a sweep's progress.
      description: |
        A `text/event-stream`, as for a job: events named `progress` (data:
        a `SweepProgress` as JSON) at short intervals while points remain,
        and a final event named `end` (data: the `SweepProgress` with a
        final status) once every point has ended; the server then closes
        the stream. A stream opened on a sweep that has ended sends only
        the `end` event. The browser page follows a sweep with it.
      responses:
        '200':
          description: The event stream.
          content:
            text/event-stream:
              schema:
                type: object
                description: |
                  One server-sent event (the stream is a sequence of
                  them). `event: progress` or `event: end`, with `data` a
                  `SweepProgress` as JSON (see
                  components.schemas.SweepProgress).
                required: [event, data]
                additionalProperties: true
                properties:
                  event:
                    type: string
                    description: Event name.
                    enum: [progress, end]
                  data:
                    type: string
                    description: JSON text of a SweepProgress.
              example: |
                event: progress
                data: {"id":"swp-0193c1b2e4f07a3c9d2e5f6a7b8c9d01","status":"running","progress":{"done":1,"total":4}}

                event: end
                data: {"id":"swp-0193c1b2e4f07a3c9d2e5f6a7b8c9d01","status":"succeeded","progress":{"done":4,"total":4}}
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/sweeps/{id}/plot.svg:
    parameters:
      - $ref: '#/components/parameters/SweepId'
    get:
      tags: [sweeps]
      operationId: sweepPlotSvg
      summary: A sweep's velocity or efficiency as an SVG plot.
      description: |
        The succeeded points against the first varied field. The x axis has
        the sweep's own scale: a range's (`linear` or `log`); for a list of
        values, log when they are positive and evenly spaced on a log scale
        (a constant ratio, like 1, 2, 4, 8) or spread unevenly over a
        factor of 10 or more, else linear. Linear ticks step by 1, 2 or 5
        times a power of ten; log ticks are 1, 2 and 5 of each decade (the
        linear steps within less than a decade). Each point has an error bar
        from its error estimate (an element of class `error-bar`; the error
        of the values the point reports, extrapolated or raw), drawn over
        its marker with caps wider than it; where a bar is within its marker
        the key says "error smaller than the marker". A point reported raw
        (not extrapolated) is a larger hollow marker (class `hollow`),
        named in the key. The exact linear theory is drawn as a dashed
        line when only sp varies. The title
        names the scene (drive, amplitude or end angle, drag ratio,
        resolution); the axes their quantity and unit (`Sp (Sperm number)`,
        `velocity (L per cycle)`, a power of ten moved into the unit when
        the values are small). A sweep with no succeeded point answers 200
        with a plot that says "no successful point to plot".
      parameters:
        - name: y
          in: query
          required: false
          description: Which cycle average to plot.
          schema:
            type: string
            enum: [velocity, efficiency]
            default: velocity
      responses:
        '200':
          description: The plot.
          content:
            image/svg+xml:
              schema:
                type: string
        '400':
          $ref: '#/components/responses/InvalidParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '404':
          $ref: '#/components/responses/NotFound'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/theory:
    get:
      tags: [theory]
      operationId: theory
      summary: Exact small-amplitude linear theory for one drive.
      description: |
        The linear theory of docs/model.md (exact, four exponential
        modes), computed at once. Give exactly one of `amplitude` and
        `max_angle_deg` (the latter for a torque drive only: B is then
        chosen so that the end angle's amplitude is `max_angle_deg`).
        Missing, unparsable or incompatible parameters (neither or both of
        `amplitude` and `max_angle_deg`, `max_angle_deg` with a heave) are
        400 `invalid_parameter`. The values take the job spec's ranges,
        checked by the same rules with the same messages (`sp` in (0, 1000],
        `amplitude` in (0, 1] for heave and (0, 1e4] for torque,
        `max_angle_deg` in (0, 120], `drag_ratio` in (0, 100]; and `sp` at
        least 1e-12, where the theory's series ends): a value out of range
        is 422 `invalid_field`, `field` naming the parameter and `message`
        the rule and the value (for example `must be > 0 and <= 1 (lengths
        of the filament); got 100`).
      parameters:
        - name: drive
          in: query
          required: true
          description: Drive at s = 0.
          schema:
            type: string
            enum: [heave, torque]
        - name: sp
          in: query
          required: true
          description: Sperm number Sp = L (omega xi_perp / k)^(1/4), dimensionless.
          schema:
            type: number
            minimum: 1.0e-12
            maximum: 1000
        - name: amplitude
          in: query
          required: false
          description: Drive amplitude, h0 / L (heave, at most 1) or B L / k (torque, at most 1e4); dimensionless.
          schema:
            type: number
            minimum: 0
            exclusiveMinimum: true
            maximum: 10000
        - name: max_angle_deg
          in: query
          required: false
          description: Torque only; amplitude of the tangent angle at s = 0, degrees.
          schema:
            type: number
            minimum: 0
            exclusiveMinimum: true
            maximum: 120
        - name: drag_ratio
          in: query
          required: false
          description: xi_perp / xi_par, dimensionless.
          schema:
            type: number
            minimum: 0
            exclusiveMinimum: true
            maximum: 100
            default: 1.5
        - name: model
          in: query
          required: false
          description: The drag law. The linear theory is local drag's only; `rpy` (or any `radius`) is 422 `invalid_field` with `field` model, naming the local counterpart's drag ratio when `radius` is given.
          schema:
            type: string
            enum: [local, rpy]
            default: local
        - name: radius
          in: query
          required: false
          description: RPY only, and so refused (see `model`); the beads' radius a / L.
          schema:
            type: number
      responses:
        '200':
          description: The theory's cycle averages.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Theory'
              examples:
                heave:
                  summary: drive=heave&sp=4&amplitude=0.01
                  value:
                    drive: heave
                    sp: 4.0
                    drag_ratio: 1.5
                    amplitude: 0.01
                    velocity: -6.513423369290661e-05
                    power: 0.5764682325861522
                    dissipation: 0.5764682325861521
                    efficiency: 8.144645220344904e-06
                    y: 1.1728282666822747
                torque:
                  summary: drive=torque&sp=4&max_angle_deg=60
                  value:
                    drive: torque
                    sp: 4.0
                    drag_ratio: 1.5
                    amplitude: 2.9346927692584948
                    velocity: -0.02642257869635077
                    power: 134.45124262749573
                    dissipation: 134.45124262749567
                    efficiency: 0.005746646921558582
                    angle_amplitude_deg: 59.999999999999986
        '400':
          $ref: '#/components/responses/InvalidParameter'
        '401':
          $ref: '#/components/responses/Unauthorized'
        '422':
          $ref: '#/components/responses/InvalidField'
        '503':
          $ref: '#/components/responses/Unavailable'
components:
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: |
        Needed on every route but /healthz (and the browser page, which is
        not part of this API) when the service is started with
        an API token (`--token` or `FILAMENT_TOKEN`): send
        `Authorization: Bearer TOKEN`. Without it, or with a wrong token,
        the answer is 401 `unauthorized` with `WWW-Authenticate: Bearer`.
        /healthz never needs it.
  parameters:
    JobId:
      name: id
      in: path
      required: true
      description: Job id, as returned by POST /v1/jobs (opaque string).
      schema:
        type: string
    SweepId:
      name: id
      in: path
      required: true
      description: Sweep id, as returned by POST /v1/sweeps (opaque string).
      schema:
        type: string
    IdempotencyKey:
      name: Idempotency-Key
      in: header
      required: false
      description: |
        Makes a retry safe: the same key with the same body (as JSON, its
        whitespace aside) answers 202 with the resource the first request
        created, as it stands, and creates nothing; the same key with
        another body is 422 `idempotency_mismatch`. Keys are kept for at
        least 24 hours, one set per route. At most 255 characters (400
        `invalid_parameter` otherwise).
      schema:
        type: string
        minLength: 1
        maxLength: 255
  headers:
    JobLocation:
      description: Path of the new job, /v1/jobs/{id}.
      schema:
        type: string
        example: /v1/jobs/job-0193c1b2e4f07a3c9d2e5f6a7b8c9d01
    SweepLocation:
      description: Path of the new sweep, /v1/sweeps/{id}.
      schema:
        type: string
        example: /v1/sweeps/swp-0193c1b2e4f17b4d8e3f6a7b8c9d0e12
    RetryAfter:
      description: Seconds to wait before retrying.
      schema:
        type: integer
        minimum: 0
  responses:
    InvalidJson:
      description: The body is not syntactically valid JSON (code `invalid_json`), or the `Idempotency-Key` header is not 1 to 255 visible ASCII characters (code `invalid_parameter`).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: invalid_json, message: 'the body is not valid JSON: trailing characters at line 1 column 51'}
    InvalidParameter:
      description: A query parameter is missing, unparsable or not an allowed value (code `invalid_parameter`).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: invalid_parameter, message: 'page_size: must be an integer between 1 and 1000; got 0', field: page_size}
    Unauthorized:
      description: A bearer token is required and was missing or wrong (code `unauthorized`).
      headers:
        WWW-Authenticate:
          description: Always `Bearer`.
          schema:
            type: string
            enum: [Bearer]
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: unauthorized, message: 'missing or invalid bearer token'}
    NotFound:
      description: No such job, sweep or route (code `not_found`).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: not_found, message: 'no job with id 42'}
    MethodNotAllowed:
      description: The route does not accept this method (code `method_not_allowed`); any route may answer it.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: method_not_allowed, message: 'DELETE is not allowed on /v1/jobs'}
    Conflict:
      description: Every affected job has already ended (succeeded, failed or cancelled) (code `conflict`).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: conflict, message: 'job has already succeeded'}
    DeleteConflict:
      description: Nothing was deleted (code `conflict`) because the job or a sweep's point is queued or running (cancel it first), or the job is a sweep's point (delete the sweep, once its points have all ended). The message says what to do first and never suggests a delete that would be refused in turn; for a sweep whose cancel is under way, to wait for its running points to stop.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: conflict, message: 'job job-0193c1b2e4f07a3c9d2e5f6a7b8c9d01 is running: only an ended job can be deleted; cancel it first (POST /v1/jobs/job-0193c1b2e4f07a3c9d2e5f6a7b8c9d01/cancel) and delete it once it has ended'}
    PayloadTooLarge:
      description: The body is above the service's size limit, `--max-body-bytes` (code `payload_too_large`); the message states the limit in bytes.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: payload_too_large, message: "the request body is larger than the service's limit of 1048576 bytes (--max-body-bytes)"}
    InvalidSpec:
      description: A spec field is missing, has the wrong type or broke a rule (`invalid_field`), or is not known (`unknown_field`), or the job's estimated cost is above the service's cap (`too_costly`, field `beads`); `field` is its dotted path. Or the `Idempotency-Key` was sent before with another body (`idempotency_mismatch`, field `Idempotency-Key`).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          examples:
            invalid_field:
              value:
                error: {code: invalid_field, message: 'must be > 0 and <= 1 (lengths of the filament); got 1.5', field: drive.amplitude}
            unknown_field:
              value:
                error: {code: unknown_field, message: 'unknown field `bead`', field: bead}
            too_costly:
              value:
                error: {code: too_costly, message: 'the estimated cost beads x steps_per_cycle x cycles = 2000 x 1000000 x 400 = 8e11 bead-steps is above the service''s cap of 1e11 (--max-cost); lower beads, steps_per_cycle or cycles', field: beads}
            idempotency_mismatch:
              value:
                error: {code: idempotency_mismatch, message: 'Idempotency-Key retry-1 was used with another body; send the same body to get the same resource, or a new key for a new submission', field: Idempotency-Key}
    InvalidSweep:
      description: |
        A base or vary field broke a rule (`invalid_field`), is not known
        (`unknown_field`), the sweep expands to more points than the
        service accepts (`too_many_points`), or a point's estimated cost is
        above the service's cap (`too_costly`, field `base.beads`). `field`
        is the dotted path, e.g. `base.drive.amplitude` or `vary.sp.steps`.
        Or the `Idempotency-Key` was sent before with another body
        (`idempotency_mismatch`, field `Idempotency-Key`).
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          examples:
            invalid_field:
              value:
                error: {code: invalid_field, message: 'must be > 0 and <= 1000; got 0', field: vary.sp}
            too_many_points:
              value:
                error: {code: too_many_points, message: 'the sweep has 1000000 points, more than the service accepts', field: vary}
    InvalidField:
      description: A parameter is out of its range (code `invalid_field`); `field` names it.
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: invalid_field, message: 'sp: must be finite and in [1e-12, 1e6]; got 2000000', field: sp}
    QueueFull:
      description: The job queue is full (code `queue_full`); retry after `Retry-After` seconds.
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: queue_full, message: 'the job queue is full; retry later'}
    Unavailable:
      description: The service cannot serve the request now (code `unavailable`); the store failed, or the service is shutting down (a submission while it drains, with `Retry-After`).
      headers:
        Retry-After:
          $ref: '#/components/headers/RetryAfter'
      content:
        application/json:
          schema:
            $ref: '#/components/schemas/Error'
          example:
            error: {code: unavailable, message: 'the result store is unavailable'}
  schemas:
    # ------------------------------------------------------------------ errors
    Error:
      type: object
      description: The body of every 4xx and 5xx answer.
      required: [error]
      additionalProperties: true
      properties:
        error:
          $ref: '#/components/schemas/ErrorDetail'
    ErrorDetail:
      type: object
      description: What went wrong (the `error` of an `Error`, and of a refused `SweepCheck`).
      required: [code, message]
      additionalProperties: true
      properties:
        code:
          type: string
          description: Machine-readable cause.
          enum:
            - invalid_json
            - invalid_parameter
            - unauthorized
            - not_found
            - method_not_allowed
            - conflict
            - payload_too_large
            - invalid_field
            - unknown_field
            - too_many_points
            - too_costly
            - idempotency_mismatch
            - queue_full
            - unavailable
        message:
          type: string
          description: Human-readable explanation naming the rule and the value.
        field:
          type: string
          description: Dotted path of the offending input field (e.g. `drive.amplitude`) or the name of the query parameter.
    Health:
      type: object
      required: [status, version]
      additionalProperties: true
      properties:
        status:
          type: string
          enum: [ok]
          description: Always `ok` when the service answers.
        version:
          type: string
          description: The crate version of the running binary (as `filament --version`).
          example: 0.1.0
        commit:
          type: string
          description: |
            Short git commit the binary was built from; absent when the build
            did not know it (a container build without `FILAMENT_GIT_COMMIT`).
          example: 1a2b3c4
    # ------------------------------------------------------------------ inputs
    JobSpec:
      type: object
      description: |
        One simulation. Only `drive` and `sp` (or `physical`, lab units
        from which sp and drag_ratio are derived) are required; every other
        field has a default (filled in and echoed in `RunResult.spec`).
        Unknown fields are rejected (422 `unknown_field`).
      required: [drive]
      additionalProperties: false
      properties:
        drive:
          $ref: '#/components/schemas/DriveSpec'
        physical:
          $ref: '#/components/schemas/PhysicalSpec'
        sp:
          type: number
          description: Sperm number Sp = L (omega xi_perp / k)^(1/4), dimensionless; sets omega = Sp^4.
          minimum: 0
          exclusiveMinimum: true
          maximum: 1000
        drag_ratio:
          type: number
          description: Drag ratio xi_perp / xi_par, dimensionless (default 1.5, the paper's).
          minimum: 0
          exclusiveMinimum: true
          maximum: 100
          default: 1.5
        hydrodynamics:
          $ref: '#/components/schemas/HydrodynamicsSpec'
        beads:
          type: integer
          description: Number of beads n (n - 1 rigid links of length L / (n - 1)); default ceil(120 x (1 + 0.3 Sp)) clamped to [100, 1000].
          minimum: 3
          maximum: 2000
        integrator:
          type: string
          description: Time integrator; `implicit` (BDF2, step set by accuracy only) or `paper` (the paper's damped Newton with a small mass, explicit).
          enum: [implicit, paper]
          default: implicit
        discretisation:
          type: string
          description: How the filament is cut into beads (docs/model.md, "The discrete model"); `trapezoid` (end beads with half an interior bead's drag xi dl, bending constant k / dl; second order in 1 / n; the default with the implicit integrator) or `paper` (the paper's model, equal drag xi L / n on every bead, bending constant (n - 1/2) k / L; first order in 1 / n; the only one the paper integrator runs).
          enum: [trapezoid, paper]
        steps_per_cycle:
          type: integer
          description: Time steps per drive period T = 2 pi / Sp^4; default for the implicit integrator 200, and below Sp 2 3000 / Sp^4 rounded up to a hundred, so that a step stays under half the slowest bending mode's relaxation time, down to Sp 0.7; below Sp 0.7 2000, where every mode relaxes within a step; half the stability bound for the paper's.
          minimum: 4
          maximum: 1000000000
        cycles:
          type: integer
          description: Largest number of drive cycles to run (the run stops earlier once the averages have settled).
          minimum: 1
          maximum: 100000
          default: 400
        tolerance:
          type: number
          description: Relative change of velocity and power (last and estimated still to come) below which the run stops; dimensionless.
          minimum: 0
          exclusiveMinimum: true
          maximum: 1
          default: 0.0001
        start:
          type: string
          description: Initial shape; `straight` (at rest on the x axis) or `linear` (the linear theory's periodic shape at t = 0). When the solver chooses the resolution (`tolerance` without `beads` or `steps_per_cycle`), only its first iteration starts here; each refinement starts from the previous iteration's final shape, resampled to its bead count, unless `outputs.time_series` is asked for.
          enum: [straight, linear]
          default: straight
        mass:
          type: number
          description: Total filament mass, paper integrator only, in units of xi_perp^2 L^5 / k; default gives an inertia time of 1e-3 / omega.
          minimum: 0
          exclusiveMinimum: true
        outputs:
          $ref: '#/components/schemas/OutputsSpec'
        error_estimate:
          type: boolean
          description: Estimate the numerical error with companion runs at twice the steps, twice and half the links (default true; false runs the main run only).
    HydrodynamicsSpec:
      type: object
      description: |
        The drag law (docs/model.md, "Hydrodynamics"). `local` (the
        default): resistive force theory with `drag_ratio`. `rpy`:
        Rotne-Prager-Yamakawa hydrodynamic interactions between the beads,
        spheres of radius a = `radius` L, in a fluid of viscosity
        (ln(L / a) + 1/2) / (4 pi) (xi_perp = 1). With `rpy`, `drag_ratio`,
        `integrator: paper` and `discretisation: paper` are each 422
        `invalid_field` naming both fields; with `physical`, the radius
        comes from `physical.radius_nm` over `physical.length_um`.
      required: [model]
      additionalProperties: false
      properties:
        model:
          type: string
          enum: [local, rpy]
          default: local
        radius:
          type: number
          description: RPY only; the beads' radius a / L, dimensionless. Default bead count at least 1 / a + 1 (beads at most 1000).
          minimum: 0
          exclusiveMinimum: true
          maximum: 0.1
    HydrodynamicsReport:
      type: object
      description: The drag law as run.
      required: [model]
      additionalProperties: false
      properties:
        model:
          type: string
          enum: [local, rpy]
        drag_ratio:
          type: number
          description: Local drag only; xi_perp / xi_par.
        radius:
          type: number
          description: RPY only; the beads' radius a / L.
        viscosity:
          type: number
          description: RPY only; the fluid's viscosity (ln(L / a) + 1/2) / (4 pi), units of xi_perp.
        local_drag_ratio:
          type: number
          description: RPY only; gamma(a) = 2 (ln(L / a) - 1/2) / (ln(L / a) + 1/2), the drag ratio of the same filament under local drag (run `model` local with this `drag_ratio` for the local counterpart).
    PhysicalSpec:
      type: object
      description: |
        The filament and the drive in lab units, instead of sp and drag_ratio.
        Drag per length from slender-body theory, xi_perp = 4 pi eta / (ln(L/a) + 1/2),
        xi_par = 2 pi eta / (ln(L/a) - 1/2) (Lauga and Powers 2009), or given directly.
      required: [length_um, bending_rigidity_pn_um2, frequency_hz]
      additionalProperties: false
      properties:
        length_um: {type: number, minimum: 0, exclusiveMinimum: true, description: "Filament length L, um."}
        bending_rigidity_pn_um2: {type: number, minimum: 0, exclusiveMinimum: true, description: "Bending rigidity k, pN um^2."}
        frequency_hz: {type: number, minimum: 0, exclusiveMinimum: true, description: "Drive frequency f, Hz."}
        viscosity_mpa_s: {type: number, minimum: 0, exclusiveMinimum: true, description: "Fluid viscosity, mPa s (with radius_nm)."}
        radius_nm: {type: number, minimum: 0, exclusiveMinimum: true, description: "Filament radius, nm (with viscosity_mpa_s)."}
        xi_perp_pn_s_um2: {type: number, minimum: 0, exclusiveMinimum: true, description: "Transverse drag per length, pN s / um^2 (with xi_par_pn_s_um2)."}
        xi_par_pn_s_um2: {type: number, minimum: 0, exclusiveMinimum: true, description: "Longitudinal drag per length, pN s / um^2."}
    PhysicalReport:
      type: object
      description: Dimensional values of the reported cycle averages, for a spec in physical units.
      required: [sp, drag_ratio, xi_perp_pn_s_um2, xi_par_pn_s_um2, omega_rad_s, velocity_um_s, velocity_x_um_s, velocity_y_um_s, power_pw]
      additionalProperties: true
      properties:
        sp: {type: number, description: "Sperm number derived from the physical values."}
        drag_ratio: {type: number, description: "xi_perp / xi_par derived."}
        xi_perp_pn_s_um2: {type: number, description: "Transverse drag per length, pN s / um^2."}
        xi_par_pn_s_um2: {type: number, description: "Longitudinal drag per length, pN s / um^2."}
        omega_rad_s: {type: number, description: "Angular frequency, rad/s."}
        velocity_um_s: {type: number, description: "Swimming velocity along the mean axis, um/s (negative towards the driven end)."}
        velocity_x_um_s: {type: number, description: "Lab-frame x-velocity of the centroid, um/s."}
        velocity_y_um_s: {type: number, description: "Lab-frame y-velocity of the centroid, um/s."}
        power_pw: {type: number, description: "Mean drive power, pW."}
        velocity_error_um_s: {type: number, description: "Estimated error of the reported velocity, um/s (when the error estimate ran)."}
        power_error_pw: {type: number, description: "Estimated error of the reported power, pW (when the error estimate ran)."}
    DriveSpec:
      description: How the filament is driven at s = 0 (docs/model.md, "The drives"); selected by `kind`.
      oneOf:
        - $ref: '#/components/schemas/HeaveDriveSpec'
        - $ref: '#/components/schemas/TorqueDriveSpec'
      discriminator:
        propertyName: kind
        mapping:
          heave: '#/components/schemas/HeaveDriveSpec'
          torque: '#/components/schemas/TorqueDriveSpec'
    HeaveDriveSpec:
      type: object
      description: Prescribed transverse position of the first bead, y_1(t) = h0 sin(omega t); x_1 free.
      required: [kind, amplitude]
      additionalProperties: false
      properties:
        kind:
          type: string
          description: Drive kind.
          enum: [heave]
        amplitude:
          type: number
          description: Heave amplitude h0 / L, dimensionless.
          minimum: 0
          exclusiveMinimum: true
          maximum: 1
    TorqueDriveSpec:
      type: object
      description: |
        A couple T(t) = B sin(omega t) on the first two beads, normal to the
        first link. Give exactly one of `amplitude` (B directly) and
        `max_angle_deg` (B found by the solver so that the end angle's
        amplitude is this).
      required: [kind]
      additionalProperties: false
      properties:
        kind:
          type: string
          description: Drive kind.
          enum: [torque]
        amplitude:
          type: number
          description: Torque amplitude B L / k, dimensionless.
          minimum: 0
          exclusiveMinimum: true
          maximum: 10000
        max_angle_deg:
          type: number
          description: Target amplitude (half the peak-to-peak swing over a periodic cycle) of the tangent angle at s = 0, degrees.
          minimum: 0
          exclusiveMinimum: true
          maximum: 120
      oneOf:
        - required: [amplitude]
        - required: [max_angle_deg]
    OutputsSpec:
      type: object
      description: Optional outputs; each is computed only when asked for.
      additionalProperties: false
      properties:
        waveform:
          type: object
          description: Stroboscopic snapshots of the bead positions over the last cycle.
          required: [snapshots]
          additionalProperties: false
          properties:
            snapshots:
              type: integer
              description: Number of snapshots, evenly spaced in phase; at most steps_per_cycle.
              minimum: 1
              maximum: 1000
        time_series:
          type: object
          description: Sampled time series over the whole run.
          required: [samples_per_cycle]
          additionalProperties: false
          properties:
            samples_per_cycle:
              type: integer
              description: Samples per drive period; at most steps_per_cycle, and samples_per_cycle x cycles at most 1e6.
              minimum: 1
              maximum: 10000
    SweepSpec:
      type: object
      description: |
        A grid of jobs: `base` with the fields in `vary` replaced, point by
        point. With several keys the grid is their Cartesian product.
      required: [base, vary]
      additionalProperties: false
      properties:
        base:
          $ref: '#/components/schemas/JobSpec'
        vary:
          $ref: '#/components/schemas/Vary'
    Vary:
      type: object
      description: The fields to vary (at least one).
      minProperties: 1
      additionalProperties: false
      properties:
        sp:
          allOf:
            - $ref: '#/components/schemas/Range'
          description: Values of `sp` (Sperm number, dimensionless).
        amplitude:
          allOf:
            - $ref: '#/components/schemas/Range'
          description: Values of `drive.amplitude` (h0 / L for heave, B L / k for torque; dimensionless).
        drag_ratio:
          allOf:
            - $ref: '#/components/schemas/Range'
          description: Values of `drag_ratio` (xi_perp / xi_par, dimensionless).
        max_angle_deg:
          allOf:
            - $ref: '#/components/schemas/Range'
          description: Values of `drive.max_angle_deg` (torque drive only; degrees).
        radius:
          allOf:
            - $ref: '#/components/schemas/Range'
          description: Values of `hydrodynamics.radius` (a / L, dimensionless; a base with `hydrodynamics.model` rpy only).
    Range:
      description: The values one field takes, as a list or as an evenly spaced range.
      oneOf:
        - type: array
          description: Explicit values, in order.
          minItems: 1
          maxItems: 10000
          items:
            type: number
        - $ref: '#/components/schemas/SpacedRange'
    SpacedRange:
      type: object
      description: |
        `steps` values from `from` to `to`, both included (`steps: 1` gives
        `from` alone): evenly spaced (`linear`) or in geometric progression
        (`log`, which needs `from` and `to` > 0).
      required: [from, to, steps]
      additionalProperties: false
      properties:
        from:
          type: number
          description: First value, in the varied field's units.
        to:
          type: number
          description: Last value, in the varied field's units.
        steps:
          type: integer
          description: Number of values.
          minimum: 1
        scale:
          type: string
          description: Spacing of the values.
          enum: [linear, log]
          default: linear
    # ----------------------------------------------------------------- outputs
    Status:
      type: string
      description: Lifecycle state; `succeeded`, `failed` and `cancelled` are final.
      enum: [queued, running, succeeded, failed, cancelled]
    Progress:
      type: object
      description: How far a job has run.
      required: [fraction, cycles_done, max_cycles]
      additionalProperties: true
      properties:
        fraction:
          type: number
          description: Fraction done, 0 to 1 (cycles_done / max_cycles while running; 1 once succeeded).
          minimum: 0
          maximum: 1
        cycles_done:
          type: integer
          description: Drive cycles simulated so far.
          minimum: 0
        max_cycles:
          type: integer
          description: Largest number of cycles the job may run (its spec's `cycles`).
          minimum: 1
    JobError:
      type: object
      description: Why a job failed.
      required: [code, message]
      additionalProperties: true
      properties:
        code:
          type: string
          description: Cause, e.g. `non_finite`, `constraint_drift`, `step_above_bound`, `no_convergence`, `singular`, `invalid_field`, `internal`.
        message:
          type: string
          description: Human-readable explanation with the values involved.
        t:
          type: number
          description: Simulated time of the failure, units of xi_perp L^4 / k (numerical failures only).
    JobSummary:
      type: object
      description: A job without its spec and result (list and event-stream form).
      required: [id, status, progress, created_at]
      additionalProperties: true
      properties:
        id:
          type: string
          description: Opaque job id.
        status:
          $ref: '#/components/schemas/Status'
        progress:
          $ref: '#/components/schemas/Progress'
        created_at:
          type: string
          format: date-time
          description: When the job was submitted (RFC 3339, UTC).
        started_at:
          type: string
          format: date-time
          description: When a worker started it (RFC 3339, UTC); absent while queued.
        finished_at:
          type: string
          format: date-time
          description: When it ended (RFC 3339, UTC); present once succeeded, failed or cancelled.
        sweep_id:
          type: string
          description: The sweep this job is a point of; absent for a job submitted alone.
        cancel_requested:
          type: boolean
          description: Present (true) once a cancel was requested; a running job shows it until the worker stops it within one cycle, and keeps it once cancelled.
        error:
          $ref: '#/components/schemas/JobError'
    Job:
      description: A job; `result` when succeeded, `error` when failed.
      allOf:
        - $ref: '#/components/schemas/JobSummary'
        - type: object
          required: [spec]
          additionalProperties: true
          properties:
            spec:
              $ref: '#/components/schemas/JobSpec'
            result:
              $ref: '#/components/schemas/RunResult'
    JobListEntry:
      description: A job as listed, its summary and its spec (never its result).
      allOf:
        - $ref: '#/components/schemas/JobSummary'
        - type: object
          required: [spec]
          additionalProperties: true
          properties:
            spec:
              $ref: '#/components/schemas/JobSpec'
    JobList:
      type: object
      description: One page of jobs.
      required: [jobs]
      additionalProperties: true
      properties:
        jobs:
          type: array
          description: The jobs of this page, each with its spec and without its result.
          items:
            $ref: '#/components/schemas/JobListEntry'
        next_page_token:
          type: string
          description: Token for the next page; present only when more jobs remain.
    RunResult:
      type: object
      description: What a succeeded job computed. `waveform` and `time_series` only when asked for.
      required: [spec, drive, cycle_averages, cycles, numerics]
      additionalProperties: true
      properties:
        spec:
          allOf:
            - $ref: '#/components/schemas/JobSpec'
          description: The spec as run, every default written out.
        hydrodynamics:
          $ref: '#/components/schemas/HydrodynamicsReport'
        drive:
          $ref: '#/components/schemas/DriveReport'
        cycle_averages:
          $ref: '#/components/schemas/CycleAverages'
        cycles:
          type: array
          description: Every cycle's averages of the main run, in order (the last is the main run's own; cycle_averages carries the extrapolated values unless error_estimate.reported is raw).
          items:
            $ref: '#/components/schemas/CycleAverage'
        numerics:
          $ref: '#/components/schemas/Numerics'
        waveform:
          $ref: '#/components/schemas/Waveform'
        time_series:
          $ref: '#/components/schemas/TimeSeries'
        error_estimate:
          $ref: '#/components/schemas/ErrorEstimate'
        resolution:
          $ref: '#/components/schemas/Resolution'
        physical:
          $ref: '#/components/schemas/PhysicalReport'
    Observables:
      type: object
      description: A value (or an absolute error) for each of the three cycle averages, in their units.
      required: [velocity, power, efficiency]
      additionalProperties: true
      properties:
        velocity: {type: number, description: "Lengths per cycle."}
        power: {type: number, description: "Units of k^2 / (xi_perp L^5)."}
        efficiency: {type: number, description: "Dimensionless."}
    ErrorEstimate:
      type: object
      description: |
        Numerical error of the reported cycle averages (absolute, in their
        units; docs/model.md, "The error estimate"). The fine companions
        (twice the steps, twice the links) give the Richardson corrections
        (order 2 in dt; in n 2 for the trapezoid discretisation, 1 for the
        paper's); the coarse ones (half the steps, half the links, half of
        both) give what is left of the extrapolated values' error: the
        next-order term in each direction and the term in both, plus the
        change still to come and, for a torque by angle, what is left of
        the angle's mismatch.
      required: [reported, velocity, power, efficiency, time, transient, extrapolated, extrapolated_error, raw, raw_error]
      additionalProperties: true
      properties:
        reported:
          type: string
          enum: [raw, extrapolated]
          description: Which values cycle_averages reports. `extrapolated` (the main run plus the Richardson corrections) unless the extrapolation cannot be trusted, when `reason` says why.
        reason:
          type: string
          description: Why the raw values are reported (a run that did not settle, or no bead companion could run). The raw error is then each correction plus what is left after it.
        order_beads:
          type: number
          description: Observed order of convergence of the velocity in the number of links (expected 2 for the trapezoid discretisation, 1 for the paper's), when the differences are above the settling noise and the velocities above the still floor (equal drags give none).
        order_steps:
          type: number
          description: Observed order of convergence of the velocity in steps per cycle (expected 2), when the differences are above the settling noise and the velocities above the still floor.
        velocity: {type: number, description: "Total estimated error of the velocity, lengths per cycle."}
        power: {type: number, description: "Total estimated error of the power."}
        efficiency: {type: number, description: "Total estimated error of the efficiency."}
        time: {$ref: '#/components/schemas/Observables'}
        space: {$ref: '#/components/schemas/Observables'}
        cross:
          $ref: '#/components/schemas/Observables'
          description: The error term in both the link length and the step that the two corrections leave behind (from the companion at half of both).
        transient: {$ref: '#/components/schemas/Observables'}
        drive:
          $ref: '#/components/schemas/Observables'
          description: A torque by angle - what is left of the end angle's mismatch, through the velocity and power's dependence on it.
        max_angle_deg: {type: number, description: "A torque by angle: the estimated error, degrees, of the end angle the reported values belong to, against the angle asked for."}
        extrapolated: {$ref: '#/components/schemas/Observables'}
        extrapolated_error: {$ref: '#/components/schemas/Observables'}
        raw: {$ref: '#/components/schemas/Observables'}
        raw_error: {$ref: '#/components/schemas/Observables'}
    Resolution:
      type: object
      description: The resolution a tolerance-driven run chose (spec with tolerance and no beads or steps_per_cycle).
      required: [beads, steps_per_cycle, iterations, met, relative_error_velocity, relative_error_power, total_run_time_s]
      additionalProperties: true
      properties:
        beads: {type: integer, description: "Beads chosen."}
        steps_per_cycle: {type: integer, description: "Steps per cycle chosen."}
        iterations: {type: integer, description: "Resolutions tried."}
        met: {type: boolean, description: "Whether the estimated relative error of velocity and power is below the tolerance."}
        relative_error_velocity: {type: number, description: "Estimated relative error of the reported velocity (relative to 1e-6 of T sqrt(drag_ratio power), an efficiency of 1e-12, when the velocity is smaller: equal drags)."}
        relative_error_power: {type: number, description: "Estimated relative error of the reported power."}
        reason: {type: string, description: "Why the tolerance was not met (only when met is false)."}
        total_run_time_s: {type: number, description: "Wall time of every resolution tried, seconds."}
    CompanionRun:
      type: object
      description: One companion run of the error estimate.
      required: [role, beads, steps_per_cycle, cycles_run, run_time_s]
      additionalProperties: true
      properties:
        role: {type: string, enum: [time, time_coarse, space, space_coarse, coarse], description: "What the companion varies: twice (time) or half (time_coarse) the steps per cycle, twice (space) or half (space_coarse) the links, half of both (coarse)."}
        beads: {type: integer, description: "Its beads."}
        steps_per_cycle: {type: integer, description: "Its steps per cycle."}
        cycles_run: {type: integer, description: "Its cycles."}
        run_time_s: {type: number, description: "Its wall time, seconds."}
        values: {$ref: '#/components/schemas/Observables'}
        max_angle_deg: {type: number, description: "A torque by angle: the end angle it reached, degrees."}
    DriveReport:
      type: object
      description: The drive as run.
      required: [kind, amplitude, max_angle_deg]
      additionalProperties: true
      properties:
        kind:
          type: string
          description: Drive kind.
          enum: [heave, torque]
        amplitude:
          type: number
          description: Amplitude used, h0 / L (heave) or B L / k (torque; the value found when given by angle); dimensionless.
        max_angle_deg:
          type: number
          description: Measured amplitude of the tangent angle at s = 0 over the last cycle (extrapolated from the first two links), degrees.
        angle_iterations:
          type: integer
          description: Torque given by angle only; secant corrections of B made.
          minimum: 0
        angle_matched:
          type: boolean
          description: Torque given by angle only; whether what is left of the angle's mismatch moves the velocity and power (as the angle squared) by less than `tolerance` (the search matches to a tenth of it).
    CycleAverage:
      type: object
      description: Averages over one drive period.
      required: [velocity, velocity_x, velocity_y, power, efficiency]
      additionalProperties: true
      properties:
        velocity:
          type: number
          description: Swimming velocity, the centroid's displacement over the cycle projected on the filament's mean principal axis over that cycle (pointing from the driven end to the free end), filament lengths per cycle; negative towards the driven end. Does not depend on the orientation the start left.
        velocity_x:
          type: number
          description: Lab-frame centroid x-displacement over the cycle, filament lengths per cycle.
        velocity_y:
          type: number
          description: Lab-frame centroid y-displacement over the cycle, filament lengths per cycle.
        power:
          type: number
          description: Mean power of the drive, units of k^2 / (xi_perp L^5).
        efficiency:
          type: number
          description: xi_par L U^2 / <P>, U the swimming velocity per unit time (velocity per cycle over the period); dimensionless.
    CycleAverages:
      type: object
      description: Averages of the last cycle, and how the run ended.
      required: [velocity, velocity_x, velocity_y, power, efficiency, cycles_run, converged, axis_angle]
      additionalProperties: true
      properties:
        velocity:
          type: number
          description: Swimming velocity, the centroid's displacement over the last cycle projected on the filament's mean principal axis over that cycle (pointing from the driven end to the free end), filament lengths per cycle; negative towards the driven end. Does not depend on the orientation the start left. With the error estimate (the default) the extrapolated value unless error_estimate.reported says raw; velocity_x, velocity_y and axis_angle are always the main run's.
        velocity_x:
          type: number
          description: Lab-frame centroid x-displacement over the cycle, filament lengths per cycle.
        velocity_y:
          type: number
          description: Lab-frame centroid y-displacement over the cycle, filament lengths per cycle.
        power:
          type: number
          description: Mean drive power, units of k^2 / (xi_perp L^5).
        efficiency:
          type: number
          description: xi_par L U^2 / <P>, dimensionless.
        cycles_run:
          type: integer
          description: Cycles simulated.
          minimum: 1
        converged:
          type: boolean
          description: Whether the averages settled to `tolerance` (and, for a torque given by angle, the angle matched) before `cycles` ran out.
        axis_angle:
          type: number
          description: Mean angle of the filament's principal axis (pointing from the driven end to the free end) to the x axis over the last cycle, radians.
    Numerics:
      type: object
      description: How the answer was computed.
      required: [integrator, beads, dt, steps_per_cycle, steps, run_time_s, max_link_error]
      additionalProperties: true
      properties:
        integrator:
          type: string
          description: Integrator used.
          enum: [implicit, paper]
        beads:
          type: integer
          description: Number of beads n.
        dt:
          type: number
          description: Time step, units of xi_perp L^4 / k.
        steps_per_cycle:
          type: integer
          description: Time steps per period.
        steps:
          type: integer
          description: Time steps taken in all.
        run_time_s:
          type: number
          description: Wall-clock run time, seconds.
        max_link_error:
          type: number
          description: Largest relative link-length error seen (checked every step against 1e-9); dimensionless.
        bead_mass:
          type: number
          description: Paper integrator only; mass of one bead, units of xi_perp^2 L^5 / k.
        stability_bound:
          type: number
          description: Paper integrator only; largest stable time step, units of xi_perp L^4 / k.
        companion_runs:
          type: array
          description: The error estimate's companion runs, with their run times.
          items:
            $ref: '#/components/schemas/CompanionRun'
    Waveform:
      type: object
      description: Stroboscopic snapshots over the last cycle.
      required: [phase, t, x, y]
      additionalProperties: true
      properties:
        phase:
          type: array
          description: Snapshot times from the start of the cycle, in periods (0 to 1).
          items: {type: number}
        t:
          type: array
          description: Absolute snapshot times, units of xi_perp L^4 / k.
          items: {type: number}
        x:
          type: array
          description: Bead x positions, one array of n values per snapshot, units of L.
          items:
            type: array
            items: {type: number}
        y:
          type: array
          description: Bead y positions, one array of n values per snapshot, units of L.
          items:
            type: array
            items: {type: number}
    TimeSeries:
      type: object
      description: Samples over the whole run (samples_per_cycle per period), all arrays of equal length.
      required: [t, centroid_x, centroid_y, driven_x, driven_y, drive, power]
      additionalProperties: true
      properties:
        t:
          type: array
          description: Sample times, units of xi_perp L^4 / k.
          items: {type: number}
        centroid_x:
          type: array
          description: Bead centroid x, units of L.
          items: {type: number}
        centroid_y:
          type: array
          description: Bead centroid y, units of L.
          items: {type: number}
        driven_x:
          type: array
          description: Driven (first) bead x, units of L.
          items: {type: number}
        driven_y:
          type: array
          description: Driven (first) bead y, units of L.
          items: {type: number}
        drive:
          type: array
          description: Drive force on the first bead in y (heave, units of k / L^2) or torque (torque, units of k / L).
          items: {type: number}
        power:
          type: array
          description: Instantaneous drive power (work over the last step / dt), units of k^2 / (xi_perp L^5).
          items: {type: number}
    SweepSummary:
      type: object
      description: A sweep as listed, without its rows; `status` as in `Sweep`.
      required: [id, status, progress, counts, created_at, base, vary]
      additionalProperties: true
      properties:
        id:
          type: string
          description: Opaque sweep id.
        status:
          $ref: '#/components/schemas/Status'
        progress:
          $ref: '#/components/schemas/SweepCounts'
        counts:
          $ref: '#/components/schemas/SweepStatusCounts'
        created_at:
          type: string
          format: date-time
          description: When the sweep was submitted (RFC 3339, UTC).
        base:
          allOf:
            - $ref: '#/components/schemas/JobSpec'
          description: The base spec as submitted.
        vary:
          type: object
          description: The `vary` object as submitted.
    SweepList:
      type: object
      description: One page of sweeps, newest first.
      required: [sweeps]
      additionalProperties: true
      properties:
        sweeps:
          type: array
          description: The sweeps of this page.
          items:
            $ref: '#/components/schemas/SweepSummary'
        next_page_token:
          type: string
          description: Token for the next page; present only when more sweeps remain.
    SweepCheck:
      type: object
      description: A sweep's dry run (`POST /v1/sweeps?dry_run=true`).
      required: [valid]
      additionalProperties: true
      properties:
        valid:
          type: boolean
          description: Whether a submission of this body would be accepted (short of the queue's room).
        points:
          type: integer
          description: When valid, the points the sweep expands to.
          minimum: 1
        error:
          allOf:
            - $ref: '#/components/schemas/ErrorDetail'
          description: When not valid, the `error` a submission would get.
    SweepCounts:
      type: object
      description: A sweep's points ended so far.
      required: [done, total]
      additionalProperties: true
      properties:
        done:
          type: integer
          description: Points that have ended (succeeded, failed or cancelled).
          minimum: 0
        total:
          type: integer
          description: Points in the sweep.
          minimum: 1
    SweepStatusCounts:
      type: object
      description: |
        A sweep's points by status: of a cancelled sweep, `succeeded +
        failed` ran to an end and `cancelled` did not.
      required: [queued, running, succeeded, failed, cancelled]
      additionalProperties: true
      properties:
        queued:
          type: integer
          description: Points waiting to run.
          minimum: 0
        running:
          type: integer
          description: Points running.
          minimum: 0
        succeeded:
          type: integer
          description: Points that succeeded.
          minimum: 0
        failed:
          type: integer
          description: Points that failed.
          minimum: 0
        cancelled:
          type: integer
          description: Points cancelled.
          minimum: 0
    SweepProgress:
      type: object
      description: A sweep's status and points ended, as its event stream sends them; `status` as in `Sweep`.
      required: [id, status, progress, counts]
      additionalProperties: true
      properties:
        id:
          type: string
          description: Opaque sweep id.
        status:
          $ref: '#/components/schemas/Status'
        progress:
          $ref: '#/components/schemas/SweepCounts'
        counts:
          $ref: '#/components/schemas/SweepStatusCounts'
    Sweep:
      type: object
      description: |
        A sweep and its points. `status`: `queued` until a point starts,
        `running` while points remain, `succeeded` when every point
        succeeded, `failed` when every point has ended and at least one
        failed, `cancelled` when every point has ended after the sweep was
        cancelled (or every point that did not succeed was cancelled).
      required: [id, status, progress, counts, created_at, base, vary, rows]
      additionalProperties: true
      properties:
        id:
          type: string
          description: Opaque sweep id.
        status:
          $ref: '#/components/schemas/Status'
        progress:
          $ref: '#/components/schemas/SweepCounts'
        counts:
          $ref: '#/components/schemas/SweepStatusCounts'
        created_at:
          type: string
          format: date-time
          description: When the sweep was submitted (RFC 3339, UTC).
        base:
          allOf:
            - $ref: '#/components/schemas/JobSpec'
          description: The base spec as submitted.
        vary:
          type: object
          description: The `vary` object as submitted.
          additionalProperties: true
        rows:
          type: array
          description: One row per point, in `index` order.
          items:
            $ref: '#/components/schemas/SweepRow'
    SweepRow:
      type: object
      description: One point of a sweep; the cycle-average fields are present when the point succeeded.
      required: [index, job_id, status, sp, drag_ratio]
      additionalProperties: true
      properties:
        index:
          type: integer
          description: Position of the point in the grid, from 0.
          minimum: 0
        job_id:
          type: string
          description: Id of the point's job (GET /v1/jobs/{job_id} for the full result).
        status:
          $ref: '#/components/schemas/Status'
        sp:
          type: number
          description: Sperm number of the point, dimensionless.
        amplitude:
          type: number
          description: Drive amplitude, h0 / L (heave) or B L / k (torque); absent for a torque given by angle.
        max_angle_deg:
          type: number
          description: Target end-angle amplitude of a torque given by angle, degrees; absent otherwise.
        drag_ratio:
          type: number
          description: xi_perp / xi_par of the point, dimensionless (for RPY its local counterpart's gamma(a)).
        velocity:
          type: number
          description: Swimming velocity along the filament's mean axis, filament lengths per cycle (negative towards the driven end).
        velocity_x:
          type: number
          description: Lab-frame centroid x-velocity, filament lengths per cycle.
        velocity_y:
          type: number
          description: Lab-frame centroid y-velocity, filament lengths per cycle.
        axis_angle:
          type: number
          description: Mean principal-axis angle over the last cycle, radians.
        power:
          type: number
          description: Mean drive power, units of k^2 / (xi_perp L^5).
        efficiency:
          type: number
          description: xi_par L U^2 / <P>, dimensionless.
        cycles_run:
          type: integer
          description: Cycles simulated.
        converged:
          type: boolean
          description: Whether the averages settled before `cycles` ran out.
        error:
          type: string
          description: Why the point failed (its error code and message); present when failed.
        error_code:
          type: string
          description: The failed point's error code (as its job's `error.code`); present when failed.
        error_message:
          type: string
          description: The failed point's error message (as its job's `error.message`); present when failed.
        velocity_error:
          type: number
          description: Estimated absolute error of `velocity`, lengths per cycle (`error_estimate.velocity` of the result); present when succeeded with an error estimate.
        power_error:
          type: number
          description: Estimated absolute error of `power`, units of k^2 / (xi_perp L^5); present when succeeded with an error estimate.
        efficiency_error:
          type: number
          description: Estimated absolute error of `efficiency`, dimensionless; present when succeeded with an error estimate.
        reported:
          type: string
          enum: [raw, extrapolated]
          description: Which values the averages are (`error_estimate.reported` of the result); present when succeeded with an error estimate.
        model:
          type: string
          enum: [local, rpy]
          description: The point's drag law.
        radius:
          type: number
          description: RPY only; the point's bead radius a / L.
    Theory:
      type: object
      description: Cycle averages of the exact linear theory.
      required: [drive, sp, drag_ratio, amplitude, velocity, power, dissipation, efficiency]
      additionalProperties: true
      properties:
        drive:
          type: string
          description: Drive kind.
          enum: [heave, torque]
        sp:
          type: number
          description: Sperm number, dimensionless.
        drag_ratio:
          type: number
          description: xi_perp / xi_par, dimensionless.
        amplitude:
          type: number
          description: Drive amplitude used, h0 / L (heave) or B L / k (torque; found from max_angle_deg when that was given).
        velocity:
          type: number
          description: Mean swimming velocity along x, filament lengths per cycle.
        power:
          type: number
          description: Mean drive power, units of k^2 / (xi_perp L^5).
        dissipation:
          type: number
          description: Mean viscous dissipation, same units; equals power.
        efficiency:
          type: number
          description: xi_par L U^2 / <P>, dimensionless.
        y:
          type: number
          description: Heave only; Wiggins-Goldstein scaling function Y(Sp), dimensionless.
        angle_amplitude_deg:
          type: number
          description: Torque only; amplitude of the tangent angle at s = 0, degrees.
