openapi: 3.1.0
info:
  title: mitl-planner
  description: 'Plan and simulate cooperative manipulation tasks written in Metric Interval Temporal Logic.


    Units: lengths in metres, angles in radians (roll-pitch-yaw, ZYX), times in seconds.

    Errors are RFC 9457 problem details (`application/problem+json`) with a stable `type`.

    '
  version: 0.1.0
paths:
  /healthz:
    get:
      tags:
      - health
      summary: Check liveness
      description: 'Liveness: the process answers.'
      operationId: health
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /readyz:
    get:
      tags:
      - health
      summary: Check readiness
      description: 'Readiness: the grammar is loaded, the planning workers have warmed up, the job

        store takes a write (the SQLite file is the one opened, its disk has room; or Redis

        answers), and the job workers can run simulations (their compiled core loads or builds):

        503 with Retry-After otherwise.'
      operationId: ready
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /metrics:
    get:
      tags:
      - health
      summary: Read the metrics
      description: 'Prometheus metrics: requests by route and status, and their latency.'
      operationId: metrics
      responses:
        '200':
          description: Prometheus metrics in the text exposition format.
          content:
            text/plain:
              schema:
                type: string
  /v1/formulas/parse:
    post:
      tags:
      - formulas
      summary: Parse a formula
      description: 'Parse an MITL formula: its syntax tree, spellings, negation normal form and facts.


        Computed in the planning pool (like a plan: fair slots, 503 ``busy`` when none frees),

        within ``parse_time_budget_s`` and ``max_parse_answer_bytes`` (beyond: 422

        ``budget-exceeded``).'
      operationId: parseFormula
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ParseRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ParseResponse'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Request body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: &id001
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/automata:
    post:
      tags:
      - automata
      summary: Export a formula's timed Büchi automaton
      description: 'Translate a formula to its timed Büchi automaton and export it.


        An automaton whose estimated size is over ``max_tba_locations`` is refused (422

        ``automaton-too-large``) before it is built; an export over ``max_tba_edges`` or

        ``automaton_time_budget_s`` answers 422 ``budget-exceeded``.'
      operationId: exportAutomaton
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/AutomatonRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/AutomatonResponse'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Request body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/workspaces/preview:
    post:
      tags:
      - workspaces
      summary: Preview a workspace
      description: 'Region ids, centres, labels and adjacency of a workspace, with a picture of it.


        Computed in a planning worker under the plan budgets (cells, cells covered by label

        boxes, seconds); a picture is drawn for grids of at most max_preview_picture_cells.'
      operationId: previewWorkspace
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PreviewRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PreviewResponse'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Request body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/plans:
    post:
      tags:
      - plans
      summary: Plan a task
      description: Plan a timed run that satisfies the MITL task, or explain why none exists.
      operationId: createPlan
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/PlanRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PlanResponse'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Request body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/verify:
    post:
      tags:
      - verify
      summary: Check a timed word against a formula
      description: 'Decide whether a timed word (lasso or finite) satisfies a formula.


        Computed in the planning pool (like a plan: fair slots, 503 ``busy`` when none frees),

        body validation included, within ``verify_max_work`` (checked before it runs) and

        ``verify_time_budget_s`` (beyond either: 422 ``budget-exceeded``).'
      operationId: verifyWord
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/VerifyRequest'
        required: true
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/VerifyResponse'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Request body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/examples/paper:
    get:
      tags:
      - examples
      summary: Get the paper's example
      description: The paper's example (Verginis and Dimarogonas, ACC 2017) as ready request bodies.
      operationId: paperExample
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/PaperExample'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/simulations:
    post:
      tags:
      - simulations
      summary: Simulate a task or a run
      description: 'Submit a simulation: plan the task (or take the given run), then execute it as a job.


        The submission validates and stores (in milliseconds, whatever the load); the planning

        and the checks that cost more than that happen in the job.'
      operationId: createSimulation
      parameters:
      - name: Idempotency-Key
        in: header
        required: false
        schema:
          anyOf:
          - type: string
            minLength: 1
            maxLength: 255
          - type: 'null'
          description: 'Repeat a submission safely: the same key with the same body returns the same job;
            with another body it is a 409.'
          title: Idempotency-Key
        description: 'Repeat a submission safely: the same key with the same body returns the same job;
          with another body it is a 409.'
      requestBody:
        required: true
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/SimulationRequest'
      responses:
        '202':
          description: 'Accepted: the job is stored; follow it at Location.'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
          headers:
            Location:
              schema:
                type: string
              description: The job's URL.
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Conflict
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Request body too large
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs:
    get:
      tags:
      - jobs
      summary: List jobs
      description: List jobs, newest first, a page at a time.
      operationId: listJobs
      parameters:
      - name: status
        in: query
        required: false
        schema:
          anyOf:
          - enum:
            - queued
            - running
            - succeeded
            - failed
            - cancelled
            type: string
          - type: 'null'
          description: Only jobs with this status.
          title: Status
        description: Only jobs with this status.
      - name: limit
        in: query
        required: false
        schema:
          type: integer
          maximum: 500
          minimum: 1
          description: Page size.
          default: 50
          title: Limit
        description: Page size.
      - name: offset
        in: query
        required: false
        schema:
          type: integer
          maximum: 1000000000
          minimum: 0
          description: Jobs to skip.
          default: 0
          title: Offset
        description: Jobs to skip.
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobList'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}:
    get:
      tags:
      - jobs
      summary: Get a job
      description: 'A job: its status, progress, attempts, failure reason and inputs.'
      operationId: getJob
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
    delete:
      tags:
      - jobs
      summary: Delete a job
      description: 'Delete a job, its inputs, result and plots (409 while it runs: cancel it first).'
      operationId: deleteJob
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '204':
          description: Successful Response
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Conflict
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/result:
    get:
      tags:
      - jobs
      summary: Get a job's result
      description: 'The result of a job that succeeded (409 while it runs, or when it failed).


        Served as stored, never decoded by the server, streamed from the store in pieces (at

        most ``max_downloads`` downloads at once, ``max_downloads_per_client`` per client:

        beyond, 503 or 429 with ``Retry-After``). Samples larger than

        ``max_inline_sample_values`` are not in it (``execution.samples`` is null and a warning

        says so): read them from ``GET /v1/jobs/{job_id}/samples``.'
      operationId: getJobResult
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '200':
          description: 'The result of the job (a simulation: the plan, when one was made, and the execution:
            verdicts, failure, traces, settings).'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SimulationResult'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Conflict
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/samples:
    get:
      tags:
      - jobs
      summary: Get a simulation's samples (NDJSON)
      description: 'The sampled traces of a simulation run with ``include_samples`` (404 without),

        streamed from the store in pieces (a download: see ``GET /v1/jobs/{job_id}/result``).'
      operationId: getJobSamples
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '200':
          description: One JSON object per line and per sample, with the columns of the result's execution.samples
            (t, p_O, eta_O, p_d, eta_d, e_s, rho_s, xi_s, e_v, rho_v, xi_v, u, region, transition) as
            that row's values.
          content:
            application/x-ndjson:
              schema:
                type: string
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/cancel:
    post:
      tags:
      - jobs
      summary: Cancel a job
      description: 'Cancel a job: at once when queued, shortly when running (then 202).'
      operationId: cancelJob
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '202':
          description: 'Cancellation requested: the job is running and stops shortly.'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobOut'
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Conflict
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/events:
    get:
      tags:
      - jobs
      summary: Follow a job's progress (server-sent events)
      description: 'Follow a job''s progress as server-sent events, until it ends (429 beyond the

        server''s number of open streams).'
      operationId: streamJobEvents
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      responses:
        '200':
          description: 'Server-sent events: ''job'' (the whole job, when its status changes), ''progress''
            ({id, status, progress} when only the progress moved), then ''end'' (the final job); the stream
            closes when the job ends (''error'' first if the job store fails; ''evicted'' when its slot
            went to a client holding fewer streams).'
          content:
            text/event-stream:
              schema:
                type: string
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/plots/{name}.png:
    get:
      tags:
      - jobs
      summary: Get a plot as PNG
      description: A plot of a finished job, as PNG.
      operationId: getJobPlotPng
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: name
        in: path
        required: true
        schema:
          type: string
          description: The plot.
          enum:
          - workspace
          - tracking
          - tube
          - inputs
          - funnels
          title: Name
        description: The plot.
      responses:
        '200':
          description: The plot as PNG.
          content:
            image/png:
              schema:
                type: string
                format: binary
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/plots/{name}.svg:
    get:
      tags:
      - jobs
      summary: Get a plot as SVG
      description: A plot of a finished job, as SVG.
      operationId: getJobPlotSvg
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: name
        in: path
        required: true
        schema:
          type: string
          description: The plot.
          enum:
          - workspace
          - tracking
          - tube
          - inputs
          - funnels
          title: Name
        description: The plot.
      responses:
        '200':
          description: The plot as SVG.
          content:
            image/svg+xml:
              schema:
                type: string
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/pictures/{name}.png:
    get:
      tags:
      - jobs
      summary: Get a still of the robots as PNG
      description: A still of a finished job's robots, as PNG.
      operationId: getJobPicturePng
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: name
        in: path
        required: true
        schema:
          type: string
          description: The picture.
          enum:
          - scene_0
          - scene_1
          - scene_2
          - scene_3
          - scene_4
          - scene_5
          - scene_6
          - scene_7
          - scene_8
          - scene_9
          - scene_10
          - scene_11
          - animation
          title: Name
        description: The picture.
      responses:
        '200':
          description: The scene at one time of a run by robots (settings.plant 'mujoco') as PNG.
          content:
            image/png:
              schema:
                type: string
                format: binary
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
  /v1/jobs/{job_id}/pictures/{name}.gif:
    get:
      tags:
      - jobs
      summary: Get the animation of the robots as GIF
      description: The animation of a finished job's robots, as GIF.
      operationId: getJobPictureGif
      parameters:
      - name: job_id
        in: path
        required: true
        schema:
          type: string
          title: Job Id
      - name: name
        in: path
        required: true
        schema:
          type: string
          description: The picture.
          enum:
          - scene_0
          - scene_1
          - scene_2
          - scene_3
          - scene_4
          - scene_5
          - scene_6
          - scene_7
          - scene_8
          - scene_9
          - scene_10
          - scene_11
          - animation
          title: Name
        description: The picture.
      responses:
        '200':
          description: The animation of a run by robots (settings.plant 'mujoco') as an animated GIF.
          content:
            image/gif:
              schema:
                type: string
                format: binary
        '401':
          description: Missing or wrong API key
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: Not found
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Malformed request
          content:
            application/problem+json:
              schema: *id001
        '429':
          description: Too many requests of this kind (jobs waiting, streams, downloads); retry after
            the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: Every worker is busy; retry after the given delay
          content:
            application/problem+json:
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
      security:
      - bearer: []
      - apiKey: []
      - {}
components:
  schemas:
    AgentIn:
      properties:
        grasp:
          anyOf:
          - $ref: '#/components/schemas/GraspIn'
          - type: 'null'
          description: 'Grasp on the object; default: the paper''s agent of the same index (agents 1-3
            only).'
        translational_mass:
          anyOf:
          - items:
              type: number
            type: array
            maxItems: 3
            minItems: 3
          - type: 'null'
          title: Translational Mass
          description: kg, inertial x, y, z.
        rotational_inertia:
          anyOf:
          - items:
              type: number
            type: array
            maxItems: 3
            minItems: 3
          - type: 'null'
          title: Rotational Inertia
          description: kg m^2, principal.
        gravity_mass:
          anyOf:
          - type: number
            minimum: 0.0
          - type: 'null'
          title: Gravity Mass
          description: Weight carried (kg).
        load_share:
          anyOf:
          - type: number
            maximum: 1.0
            minimum: 0.0
          - type: 'null'
          title: Load Share
          description: c_i, in [0, 1]; give it for every agent or for none (then the shares are equal);
            the shares sum to 1 within 1e-9.
      additionalProperties: false
      type: object
      title: AgentIn
      description: 'One agent. Agents 1 to 3 default to the paper''s (grasps at the rod''s ends and centre,

        their masses); agents 4 to 16 copy the paper''s third agent''s masses and need a ``grasp``.

        Fields left out keep those defaults.'
    AutomatonFacts:
      properties:
        locations:
          type: integer
          title: Locations
        edges:
          type: integer
          title: Edges
        clocks:
          type: integer
          title: Clocks
        acceptance_sets:
          type: integer
          title: Acceptance Sets
        max_constants:
          additionalProperties:
            type: string
          type: object
          title: Max Constants
          description: Largest constant each clock is compared with (s, exact).
      additionalProperties: false
      type: object
      required:
      - locations
      - edges
      - clocks
      - acceptance_sets
      - max_constants
      title: AutomatonFacts
      description: Sizes of the explicit automaton.
    AutomatonRequest:
      properties:
        formula:
          type: string
          title: Formula
          description: The MITL formula; interval bounds in seconds.
        format:
          type: string
          enum:
          - json
          - dot
          - tchecker
          - hoa
          - uppaal
          title: Format
          description: json (this service's schema), dot (Graphviz), tchecker (for tck-liveness; acceptance
            degeneralised into a location label), hoa (untimed formulas only, for Spot), uppaal (XML for
            viewing and simulating; UPPAAL has no Büchi query).
          default: json
        non_zeno:
          type: boolean
          title: Non Zeno
          description: 'Export the non-Zeno form: one more clock (_zeno) and acceptance set (''time progress'',
            the edges'' copies guarded by _zeno >= one scaled unit, resetting it), so every accepting
            run lets time diverge and an accepting-cycle check such as tck-liveness answers for timed
            words. false: the plain automaton, whose accepting cycles may be Zeno. HOA is untimed and
            needs no such form (ignored there).'
          default: true
      additionalProperties: false
      type: object
      required:
      - formula
      title: AutomatonRequest
      description: A formula and the format to export its timed Büchi automaton in.
      examples:
      - format: tchecker
        formula: G (p -> F[0,2] q)
    AutomatonResponse:
      properties:
        formula:
          type: string
          title: Formula
        format:
          type: string
          title: Format
        media_type:
          type: string
          title: Media Type
        content:
          type: string
          title: Content
          description: The automaton in the requested format.
        non_zeno:
          type: boolean
          title: Non Zeno
          description: Whether 'content' is the non-Zeno form (then it has one more clock, one more acceptance
            set and twice the edges of 'facts', which describe the formula's automaton).
        facts:
          $ref: '#/components/schemas/AutomatonFacts'
      additionalProperties: false
      type: object
      required:
      - formula
      - format
      - media_type
      - content
      - non_zeno
      - facts
      title: AutomatonResponse
      description: The exported automaton and its facts.
    CertificateOut:
      properties:
        verdict:
          type: string
          const: satisfied
          title: Verdict
        checked_by:
          type: string
          title: Checked By
      additionalProperties: false
      type: object
      required:
      - verdict
      - checked_by
      title: CertificateOut
      description: The exact evaluator's verdict on the run's lasso word.
    ConjunctOut:
      properties:
        conjunct:
          type: string
          title: Conjunct
          description: The conjunct, in ASCII.
        feasible_with_invariants:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Feasible With Invariants
          description: 'Feasible together with the invariants G χ (null: not decided).'
        feasible_alone:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Feasible Alone
          description: 'When not: feasible without the invariants (null: not decided).'
      additionalProperties: false
      type: object
      required:
      - conjunct
      - feasible_with_invariants
      title: ConjunctOut
      description: Whether one top-level conjunct (not an invariant) is feasible.
    ControllerOptionsIn:
      properties:
        feedforward:
          type: boolean
          title: Feedforward
          description: 'Not in the paper: x*_d_dot = x_d_dot - g_s eps_s.'
          default: false
        euclidean_funnel:
          type: boolean
          title: Euclidean Funnel
          description: 'Not in the paper: rho_s0 = l0 / sqrt(3) on positions, so that ||e|| < l0 really
            holds.'
          default: false
        internal_force:
          anyOf:
          - items:
              type: number
            type: array
            maxItems: 6
            minItems: 6
          - type: 'null'
          title: Internal Force
          description: 'Not in the paper: desired internal wrench f_int_d (6), which leaves G^T u unchanged.'
        wrench_limits:
          anyOf:
          - items:
              $ref: '#/components/schemas/WrenchLimitIn'
            type: array
            maxItems: 16
            minItems: 1
          - type: 'null'
          title: Wrench Limits
          description: 'Not in the paper: per-agent wrench bounds, only checked.'
      additionalProperties: false
      type: object
      title: ControllerOptionsIn
      description: Controller options **not in the paper**, all off by default.
    DeadlineOut:
      properties:
        index:
          type: integer
          title: Index
        subformula:
          type: string
          title: Subformula
          description: The subformula it bounds, in ASCII.
        operator:
          type: string
          title: Operator
        interval:
          type: string
          title: Interval
          examples:
          - '[0,20]'
        bound:
          type: number
          title: Bound
          description: The upper bound (s).
        bound_exact:
          type: string
          title: Bound Exact
      additionalProperties: false
      type: object
      required:
      - index
      - subformula
      - operator
      - interval
      - bound
      - bound_exact
      title: DeadlineOut
      description: A finite upper bound whose widening weakens the task (F, U, X; G, R, WX negated).
    DiagnosisOut:
      properties:
        cause:
          type: string
          enum:
          - completion
          - waiting
          - deadline
          - invariants
          - conjunct
          - conflict
          - unknown
          title: Cause
          description: 'completion: a run satisfies the task but none completes it; waiting: feasible
            with stay loops; deadline: feasible without the deadlines; invariants: the invariants alone
            fail; conjunct: a conjunct fails with the invariants; conflict: each conjunct is feasible,
            not all together; unknown: the search ran out first.'
        invariants:
          items:
            type: string
          type: array
          title: Invariants
          description: The top-level invariants G χ, in ASCII.
        conjuncts:
          items:
            $ref: '#/components/schemas/ConjunctOut'
          type: array
          title: Conjuncts
        reach:
          items:
            $ref: '#/components/schemas/ReachOut'
          type: array
          title: Reach
        deadlines:
          items:
            $ref: '#/components/schemas/DeadlineOut'
          type: array
          title: Deadlines
        feasible_without_deadlines:
          anyOf:
          - type: boolean
          - type: 'null'
          title: Feasible Without Deadlines
          description: Whether the task is feasible with every deadline removed.
        waiting:
          anyOf:
          - $ref: '#/components/schemas/WaitingOut'
          - type: 'null'
        relaxations:
          items:
            $ref: '#/components/schemas/RelaxationOut'
          type: array
          title: Relaxations
        alone_useless:
          items:
            type: integer
          type: array
          title: Alone Useless
          description: Deadlines whose relaxation alone (others kept) cannot help.
        search:
          $ref: '#/components/schemas/DiagnosisSearchOut'
      additionalProperties: false
      type: object
      required:
      - cause
      - invariants
      - conjuncts
      - reach
      - deadlines
      - feasible_without_deadlines
      - relaxations
      - alone_useless
      - search
      title: DiagnosisOut
      description: Why the task is infeasible and what would make it feasible (see docs/relaxation.md).
    DiagnosisSearchOut:
      properties:
        plan_calls:
          type: integer
          title: Plan Calls
        seconds:
          type: number
          title: Seconds
        max_calls:
          type: integer
          title: Max Calls
        max_seconds:
          type: number
          title: Max Seconds
        complete:
          type: boolean
          title: Complete
          description: 'False: the caps ran out; null fields are undecided.'
        stopped:
          anyOf:
          - type: string
          - type: 'null'
          title: Stopped
          description: Why the search stopped early (a cap, or a plan call that failed).
      additionalProperties: false
      type: object
      required:
      - plan_calls
      - seconds
      - max_calls
      - max_seconds
      - complete
      title: DiagnosisSearchOut
      description: What the diagnosis spent, and whether it finished within its caps.
    EdgeDuration:
      properties:
        source:
          type: integer
          minimum: 1.0
          title: Source
          description: Region id.
        target:
          type: integer
          minimum: 1.0
          title: Target
          description: Region id (adjacent to source).
        duration:
          anyOf:
          - type: integer
          - type: number
          - type: string
          title: Duration
          description: Seconds, > 0.
      additionalProperties: false
      type: object
      required:
      - source
      - target
      - duration
      title: EdgeDuration
      description: The duration of one transition (and of its reverse, unless that is given too).
    ExecutionOut:
      properties:
        ok:
          type: boolean
          title: Ok
        summary:
          $ref: '#/components/schemas/SummaryOut'
        transitions:
          items:
            $ref: '#/components/schemas/TransitionOut'
          type: array
          title: Transitions
        failure:
          anyOf:
          - $ref: '#/components/schemas/FailureOut'
          - type: 'null'
        settings:
          additionalProperties: true
          type: object
          title: Settings
          description: 'What the execution used: gains, options, solver, workspace, system, plan, ...'
        samples:
          anyOf:
          - $ref: '#/components/schemas/SamplesOut'
          - type: 'null'
          description: Null when include_samples was off.
      additionalProperties: false
      type: object
      required:
      - ok
      - summary
      - transitions
      - failure
      - settings
      - samples
      title: ExecutionOut
      description: 'The execution: verdicts, per-transition records, failure, settings, traces.'
    FailureOut:
      properties:
        transition:
          type: integer
          title: Transition
        time:
          type: number
          title: Time
          description: When (s).
        cause:
          type: string
          enum:
          - infeasible start
          - genuine
          - numerical
          title: Cause
        dof:
          anyOf:
          - type: string
          - type: 'null'
          title: Dof
          description: The worst normalised error's DOF.
        xi:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Xi
          description: Normalised errors [s; v] (12).
        e:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: E
          description: Errors [s; v] (12).
        rho:
          items:
            anyOf:
            - type: number
            - type: 'null'
          type: array
          title: Rho
          description: Funnel radii [s; v] (12).
        message:
          type: string
          title: Message
        solver:
          additionalProperties: true
          type: object
          title: Solver
          description: Solver settings and work.
      additionalProperties: false
      type: object
      required:
      - transition
      - time
      - cause
      - dof
      - xi
      - e
      - rho
      - message
      - solver
      title: FailureOut
      description: Why the execution stopped early.
    ForceRatioOut:
      properties:
        agent:
          type: integer
          title: Agent
        expected:
          type: number
          title: Expected
        min:
          anyOf:
          - type: number
          - type: 'null'
          title: Min
        max:
          anyOf:
          - type: number
          - type: 'null'
          title: Max
        max_deviation:
          anyOf:
          - type: number
          - type: 'null'
          title: Max Deviation
        samples:
          type: integer
          title: Samples
      additionalProperties: false
      type: object
      required:
      - agent
      - expected
      - min
      - max
      - max_deviation
      - samples
      title: ForceRatioOut
      description: How one agent's share of the load compares with its prescribed share.
    FormulaFactsOut:
      properties:
        propositions:
          items:
            type: string
          type: array
          title: Propositions
          description: Atomic propositions, sorted.
        largest_constant:
          type: string
          title: Largest Constant
          description: Largest finite interval bound (s), exact.
        size:
          type: integer
          title: Size
          description: Nodes of the syntax tree.
        temporal_depth:
          type: integer
          title: Temporal Depth
          description: Nesting depth of temporal operators.
        temporal_operators:
          type: integer
          title: Temporal Operators
          description: Number of temporal operators.
        untimed:
          type: boolean
          title: Untimed
          description: 'True when every interval is [0,inf): plain LTL.'
      additionalProperties: false
      type: object
      required:
      - propositions
      - largest_constant
      - size
      - temporal_depth
      - temporal_operators
      - untimed
      title: FormulaFactsOut
      description: Facts about a formula.
    GainsIn:
      properties:
        rho_s0_position:
          anyOf:
          - type: number
            exclusiveMinimum: 0.0
          - type: 'null'
          title: Rho S0 Position
          description: rho_s0 on positions (m); none for the paper's rule rho_s0 = l0.
        rho_s0_orientation:
          type: number
          exclusiveMinimum: 0.0
          title: Rho S0 Orientation
          description: rho_s0 on orientations (rad, roll-pitch-yaw ZYX).
          default: 0.5
        rho_s_inf:
          anyOf:
          - type: number
          - items:
              type: number
            type: array
            maxItems: 6
            minItems: 6
          title: Rho S Inf
          description: 'One number for every DOF, or six: x, y, z (m) and roll, pitch, yaw (rad; Euler
            angles roll-pitch-yaw, ZYX convention).'
          default: 0.01
        l_s:
          anyOf:
          - type: number
          - items:
              type: number
            type: array
            maxItems: 6
            minItems: 6
          title: L S
          description: Funnel decay rate l_s (1/s), one or six numbers.
          default: 1.0
        g_s:
          anyOf:
          - type: number
          - items:
              type: number
            type: array
            maxItems: 6
            minItems: 6
          title: G S
          description: Pose gain g_s (1/s), one or six numbers.
          default: 0.1
        rho_v0_factor:
          type: number
          exclusiveMinimum: 1.0
          title: Rho V0 Factor
          description: rho_v0 = factor |e_v(t_j)| + offset.
          default: 2.0
        rho_v0_offset:
          type: number
          exclusiveMinimum: 0.0
          title: Rho V0 Offset
          description: rho_v0 = factor |e_v(t_j)| + offset.
          default: 0.1
        rho_v_inf:
          anyOf:
          - type: number
          - items:
              type: number
            type: array
            maxItems: 6
            minItems: 6
          title: Rho V Inf
          description: 'One number for every DOF, or six: x, y, z (m) and roll, pitch, yaw (rad; Euler
            angles roll-pitch-yaw, ZYX convention).'
          default: 0.01
        l_v:
          anyOf:
          - type: number
          - items:
              type: number
            type: array
            maxItems: 6
            minItems: 6
          title: L V
          description: Velocity funnel decay rate l_v (1/s).
          default: 1.0
        g_v:
          type: number
          exclusiveMinimum: 0.0
          title: G V
          description: Velocity gain g_v.
          default: 2.5
      additionalProperties: false
      type: object
      title: GainsIn
      description: The prescribed-performance controller's gains; the defaults are the paper's.
    GraspIn:
      properties:
        offset:
          items:
            type: number
          type: array
          maxItems: 3
          minItems: 3
          title: Offset
          description: Grasp point in the object frame (m).
          examples:
          - - 0.2
            - 0.0
            - 0.0
        orientation:
          items:
            type: number
          type: array
          maxItems: 3
          minItems: 3
          title: Orientation
          description: 'End-effector frame relative to the object frame: roll, pitch, yaw (rad; ZYX convention);
            |pitch| at most 1.2 rad (69 deg), clear of the 80 deg roll-pitch-yaw guard.'
          examples:
          - - 0.0
            - 0.0
            - 3.141592653589793
      additionalProperties: false
      type: object
      required:
      - offset
      title: GraspIn
      description: Where and how an agent holds the object, in the object's frame (rigid grasp).
    Health:
      properties:
        status:
          type: string
          title: Status
        version:
          type: string
          title: Version
      type: object
      required:
      - status
      - version
      title: Health
      description: The service is up.
    InitialIn:
      properties:
        region:
          anyOf:
          - type: integer
            minimum: 1.0
          - type: 'null'
          title: Region
          description: The initial region id.
        position:
          anyOf:
          - items:
              anyOf:
              - type: integer
              - type: number
              - type: string
              description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
                digits and an exponent within max_number_exponent).
            type: array
            maxItems: 3
            minItems: 3
          - type: 'null'
          title: Position
          description: The object's initial position p_O(0) (m); it must be within l0 of the centre of
            its region (x-y only on planar grids).
      additionalProperties: false
      type: object
      title: InitialIn
      description: 'Where the run starts: a region id, or the object''s position checked against Definition
        1.'
    JobLinks:
      properties:
        self:
          type: string
          title: Self
        result:
          type: string
          title: Result
        events:
          type: string
          title: Events
        cancel:
          type: string
          title: Cancel
        plots:
          items:
            type: string
          type: array
          title: Plots
          description: The job's plots (PNG and SVG).
        samples:
          anyOf:
          - type: string
          - type: 'null'
          title: Samples
          description: The simulation's samples as NDJSON (when it was run with include_samples).
        pictures:
          items:
            type: string
          type: array
          title: Pictures
          description: 'The robots'' pictures (settings.plant ''mujoco''): scene_k.png stills and animation.gif.'
      additionalProperties: false
      type: object
      required:
      - self
      - result
      - events
      - cancel
      title: JobLinks
      description: Where to follow the job.
    JobList:
      properties:
        items:
          items:
            $ref: '#/components/schemas/JobSummary'
          type: array
          title: Items
        total:
          type: integer
          title: Total
          description: Jobs that match, over all pages.
        limit:
          type: integer
          title: Limit
        offset:
          type: integer
          title: Offset
        next_offset:
          anyOf:
          - type: integer
          - type: 'null'
          title: Next Offset
          description: Offset of the next page, if any.
      additionalProperties: false
      type: object
      required:
      - items
      - total
      - limit
      - offset
      title: JobList
      description: A page of jobs, newest first.
    JobOut:
      properties:
        id:
          type: string
          title: Id
          description: UUID4.
        kind:
          type: string
          title: Kind
          description: '''simulation''.'
        status:
          type: string
          enum:
          - queued
          - running
          - succeeded
          - failed
          - cancelled
          title: Status
        progress:
          type: number
          maximum: 1.0
          minimum: 0.0
          title: Progress
          description: 'Fraction of the work done (a simulation: its simulated time, then its plots).'
        attempts:
          type: integer
          title: Attempts
          description: Times a worker started the job.
        max_attempts:
          type: integer
          title: Max Attempts
          description: Attempts before a job whose worker died fails.
        error:
          anyOf:
          - type: string
          - type: 'null'
          title: Error
          description: Why the job failed ('timeout', ...); for a queued job, why it was requeued.
        cancel_requested:
          type: boolean
          title: Cancel Requested
          default: false
        created_at:
          type: string
          format: date-time
          title: Created At
        updated_at:
          type: string
          format: date-time
          title: Updated At
        started_at:
          anyOf:
          - type: string
            format: date-time
          - type: 'null'
          title: Started At
          description: Start of the latest attempt.
        finished_at:
          anyOf:
          - type: string
            format: date-time
          - type: 'null'
          title: Finished At
        expires_at:
          anyOf:
          - type: string
            format: date-time
          - type: 'null'
          title: Expires At
          description: When the job and its result are deleted (retention).
        worker:
          anyOf:
          - type: string
          - type: 'null'
          title: Worker
          description: The worker running (or that last ran) it.
        outcome:
          anyOf:
          - $ref: '#/components/schemas/JobOutcome'
          - type: 'null'
          description: 'A simulation''s outcome once it ended: satisfied, violated or not-run (none while
            it is queued or running, and for other kinds).'
        links:
          $ref: '#/components/schemas/JobLinks'
        inputs:
          additionalProperties: true
          type: object
          title: Inputs
          description: What was submitted.
      additionalProperties: false
      type: object
      required:
      - id
      - kind
      - status
      - progress
      - attempts
      - max_attempts
      - created_at
      - updated_at
      - links
      - inputs
      title: JobOut
      description: A job with its inputs.
    JobOutcome:
      properties:
        verdict:
          type: string
          enum:
          - satisfied
          - violated
          - not-run
          title: Verdict
          description: '''satisfied'': every verdict held (the MITL one too, when checked); ''violated'':
            one failed (see failed_verdict, time, cause); ''not-run'': the job failed or was cancelled
            before an execution (see cause).'
          examples:
          - violated
        failed_verdict:
          anyOf:
          - type: string
          - type: 'null'
          title: Failed Verdict
          description: 'The first verdict to fail: ''initial'', ''funnel_s'', ''funnel_v'', ''tube'',
            ''containment'', ''arrival'', ''obstacles'', ''wrench_limits'', ''completed'' or ''mitl''.'
          examples:
          - funnel_s
        time:
          anyOf:
          - type: number
          - type: 'null'
          title: Time
          description: When it failed (simulated s); none for the MITL verdict.
          examples:
          - 3.25
        cause:
          anyOf:
          - type: string
          - type: 'null'
          title: Cause
          description: Why, in words.
      additionalProperties: false
      type: object
      required:
      - verdict
      title: JobOutcome
      description: What a simulation job found, next to its status (``succeeded`` only says it ran).
    JobSummary:
      properties:
        id:
          type: string
          title: Id
          description: UUID4.
        kind:
          type: string
          title: Kind
          description: '''simulation''.'
        status:
          type: string
          enum:
          - queued
          - running
          - succeeded
          - failed
          - cancelled
          title: Status
        progress:
          type: number
          maximum: 1.0
          minimum: 0.0
          title: Progress
          description: 'Fraction of the work done (a simulation: its simulated time, then its plots).'
        attempts:
          type: integer
          title: Attempts
          description: Times a worker started the job.
        max_attempts:
          type: integer
          title: Max Attempts
          description: Attempts before a job whose worker died fails.
        error:
          anyOf:
          - type: string
          - type: 'null'
          title: Error
          description: Why the job failed ('timeout', ...); for a queued job, why it was requeued.
        cancel_requested:
          type: boolean
          title: Cancel Requested
          default: false
        created_at:
          type: string
          format: date-time
          title: Created At
        updated_at:
          type: string
          format: date-time
          title: Updated At
        started_at:
          anyOf:
          - type: string
            format: date-time
          - type: 'null'
          title: Started At
          description: Start of the latest attempt.
        finished_at:
          anyOf:
          - type: string
            format: date-time
          - type: 'null'
          title: Finished At
        expires_at:
          anyOf:
          - type: string
            format: date-time
          - type: 'null'
          title: Expires At
          description: When the job and its result are deleted (retention).
        worker:
          anyOf:
          - type: string
          - type: 'null'
          title: Worker
          description: The worker running (or that last ran) it.
        outcome:
          anyOf:
          - $ref: '#/components/schemas/JobOutcome'
          - type: 'null'
          description: 'A simulation''s outcome once it ended: satisfied, violated or not-run (none while
            it is queued or running, and for other kinds).'
        links:
          $ref: '#/components/schemas/JobLinks'
      additionalProperties: false
      type: object
      required:
      - id
      - kind
      - status
      - progress
      - attempts
      - max_attempts
      - created_at
      - updated_at
      - links
      title: JobSummary
      description: 'A job: status, progress, attempts, the reason of a failure, times (UTC).'
    LabelBox:
      properties:
        name:
          type: string
          maxLength: 200
          minLength: 1
          title: Name
          description: The atomic proposition.
        lower:
          items:
            anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          type: array
          maxItems: 3
          minItems: 2
          title: Lower
          description: Lower corner (m).
        upper:
          items:
            anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          type: array
          maxItems: 3
          minItems: 2
          title: Upper
          description: Upper corner (m).
      additionalProperties: false
      type: object
      required:
      - name
      - lower
      - upper
      title: LabelBox
      description: Label every region whose cell overlaps this axis-aligned box (m).
    LabelPoint:
      properties:
        name:
          type: string
          maxLength: 200
          minLength: 1
          title: Name
          description: The atomic proposition.
        point:
          items:
            anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          type: array
          maxItems: 3
          minItems: 2
          title: Point
          description: The point (m).
      additionalProperties: false
      type: object
      required:
      - name
      - point
      title: LabelPoint
      description: Label the region whose cell contains this point (m).
    MitlOut:
      properties:
        verdict:
          type: string
          enum:
          - satisfied
          - violated
          - undetermined
          - not checked
          title: Verdict
        formula:
          anyOf:
          - type: string
          - type: 'null'
          title: Formula
          description: 'The formula, in ASCII (null: no formula).'
        reason:
          anyOf:
          - type: string
          - type: 'null'
          title: Reason
          description: Why the verdict is undetermined.
        reached:
          anyOf:
          - items:
              anyOf:
              - type: integer
              - type: 'null'
            type: array
          - type: 'null'
          title: Reached
          description: Per visit, the region reached (Definition 1), null when missed.
        word:
          anyOf:
          - items:
              prefixItems:
              - items:
                  type: string
                type: array
              - type: string
              type: array
              maxItems: 2
              minItems: 2
            type: array
          - type: 'null'
          title: Word
          description: 'The timed word judged: [labels, exact time] per position.'
        loop_start:
          anyOf:
          - type: integer
          - type: 'null'
          title: Loop Start
          description: Index in 'word' where the loop starts.
        period:
          anyOf:
          - type: string
          - type: 'null'
          title: Period
          description: The loop's period (s), exact.
      additionalProperties: false
      type: object
      required:
      - verdict
      - formula
      title: MitlOut
      description: The MITL verdict on the lasso word of the execution.
    ObjectIn:
      properties:
        mass:
          type: number
          maximum: 1000000.0
          minimum: 1.0e-06
          title: Mass
          description: 'kg, 1e-6 (a milligram) to 1e6: MuJoCo refuses a body under 1e-15 kg, and a mass
            that small only rounds away in the lumped equations.'
        inertia:
          items:
            type: number
          type: array
          maxItems: 3
          minItems: 3
          title: Inertia
          description: Principal moments in the object frame (kg m^2), each 1e-12 to 1e6.
      additionalProperties: false
      type: object
      required:
      - mass
      - inertia
      title: ObjectIn
      description: 'The manipulated object (default: the paper''s 0.4 m rod, 1 kg).'
    ObjectiveOut:
      properties:
        kind:
          type: string
          enum:
          - completion
          - weighted
          title: Kind
        value:
          type: number
          title: Value
        value_exact:
          type: string
          title: Value Exact
        description:
          type: string
          title: Description
        prefix_cost:
          type: number
          title: Prefix Cost
        cycle_cost:
          type: number
          title: Cycle Cost
        alpha:
          anyOf:
          - type: number
          - type: 'null'
          title: Alpha
        completion_time:
          anyOf:
          - type: number
          - type: 'null'
          title: Completion Time
      additionalProperties: false
      type: object
      required:
      - kind
      - value
      - value_exact
      - description
      - prefix_cost
      - cycle_cost
      title: ObjectiveOut
      description: What was minimised and its value.
    PaperExample:
      properties:
        plan:
          additionalProperties: true
          type: object
          title: Plan
          description: A body for POST /v1/plans.
        simulation:
          additionalProperties: true
          type: object
          title: Simulation
          description: 'A body for POST /v1/simulations: plan the task, then execute it with the paper''s
            gains and load shares.'
        printed_run:
          additionalProperties: true
          type: object
          title: Printed Run
          description: 'A body for POST /v1/simulations: the run the paper prints (50 s, 1-2-3-4-5-12-13-14-11-12-5),
            executed as given, beside the optimal plan (40 s).'
        notes:
          items:
            type: string
          type: array
          title: Notes
      additionalProperties: false
      type: object
      required:
      - plan
      - simulation
      - printed_run
      - notes
      title: PaperExample
      description: Request bodies that reproduce the paper's simulation study.
    ParseRequest:
      properties:
        formula:
          type: string
          title: Formula
          description: The MITL formula in ASCII, Unicode or LaTeX (a surrounding $...$ and a leading
            \phi= are ignored). Interval bounds are in seconds.
          examples:
          - G[0,inf) !obs & F[0,50] (green & F[0,20] blue)
      additionalProperties: false
      type: object
      required:
      - formula
      title: ParseRequest
      description: A formula to parse.
      examples:
      - formula: G[0,inf) !obs & F[0,50] (green & F[0,20] blue)
    ParseResponse:
      properties:
        ast:
          additionalProperties: true
          type: object
          title: Ast
          description: 'The syntax tree: nodes with ''op'', operands, ''name'', ''interval''.'
        text:
          $ref: '#/components/schemas/Spellings'
          description: The formula in ASCII, Unicode and LaTeX.
        nnf:
          $ref: '#/components/schemas/Spellings'
          description: Its negation normal form, in each style.
        nnf_ast:
          additionalProperties: true
          type: object
          title: Nnf Ast
          description: The syntax tree of the NNF.
        facts:
          $ref: '#/components/schemas/FormulaFactsOut'
      additionalProperties: false
      type: object
      required:
      - ast
      - text
      - nnf
      - nnf_ast
      - facts
      title: ParseResponse
      description: 'The parsed formula: its syntax tree, spellings, negation normal form and facts.'
    PeakInputOut:
      properties:
        agent:
          type: integer
          title: Agent
        name:
          type: string
          title: Name
        abs:
          items:
            type: number
          type: array
          title: Abs
          description: max |u_i| per DOF (N, N m).
        force_norm:
          type: number
          title: Force Norm
        force_at:
          anyOf:
          - type: number
          - type: 'null'
          title: Force At
        moment_norm:
          type: number
          title: Moment Norm
        torque_norm:
          type: number
          title: Torque Norm
      additionalProperties: false
      type: object
      required:
      - agent
      - name
      - abs
      - force_norm
      - force_at
      - moment_norm
      - torque_norm
      title: PeakInputOut
      description: The largest input of one agent over the run.
    PlanOptionsIn:
      properties:
        objective:
          type: string
          enum:
          - auto
          - completion
          - weighted
          title: Objective
          description: '''completion'': earliest completion time, then shortest cycle (needs every eventuality
            bounded or outside every G); ''weighted'': prefix + alpha * cycle; ''auto'': completion when
            the formula allows it.'
          default: auto
        alpha:
          anyOf:
          - type: integer
          - type: number
          - type: string
          title: Alpha
          description: Weight of the cycle's cost in 'weighted' (>= 0).
          default: '1'
        max_states:
          anyOf:
          - type: integer
            minimum: 1.0
          - type: 'null'
          title: Max States
          description: 'Budget: product states.'
        max_seconds:
          anyOf:
          - type: number
            exclusiveMinimum: 0.0
          - type: 'null'
          title: Max Seconds
          description: 'Budget: seconds.'
        diagnose:
          type: boolean
          title: Diagnose
          description: 'Explain an infeasible answer in ''diagnosis'': the failing part, the earliest
            reach times and the minimal relaxations of the deadlines, found with more plan calls (at most
            40, within the same time budget); false answers at once.'
          default: true
      additionalProperties: false
      type: object
      title: PlanOptionsIn
      description: How to plan.
    PlanRequest:
      properties:
        workspace:
          $ref: '#/components/schemas/WorkspaceIn'
        transitions:
          $ref: '#/components/schemas/TransitionsIn'
        initial:
          $ref: '#/components/schemas/InitialIn'
        formula:
          type: string
          title: Formula
          description: The MITL task; interval bounds in seconds.
        options:
          $ref: '#/components/schemas/PlanOptionsIn'
      additionalProperties: false
      type: object
      required:
      - workspace
      - formula
      title: PlanRequest
      description: A workspace, its transitions, the initial region and an MITL task.
      examples:
      - formula: G[0,inf) !obs & F[0,50] (green & F[0,20] blue)
        initial:
          position:
          - '1.6'
          - '2'
          - '0.44'
        transitions:
          duration: '5'
        workspace:
          cells:
          - 4
          - 4
          l0: '0.5'
          l_hat: '1.5'
          labels:
            '10':
            - obs
            '14':
            - green
            '5':
            - blue
            '6':
            - obs
    PlanResponse:
      properties:
        status:
          type: string
          enum:
          - feasible
          - infeasible
          title: Status
        formula:
          type: string
          title: Formula
          description: The task, printed in ASCII.
        initial_region:
          type: integer
          title: Initial Region
        shape:
          type: string
          enum:
          - deadline
          - general
          title: Shape
        run:
          anyOf:
          - $ref: '#/components/schemas/RunOut'
          - type: 'null'
        objective:
          anyOf:
          - $ref: '#/components/schemas/ObjectiveOut'
          - type: 'null'
        certificate:
          anyOf:
          - $ref: '#/components/schemas/CertificateOut'
          - type: 'null'
        statistics:
          $ref: '#/components/schemas/PlanStatisticsOut'
        warnings:
          items:
            type: string
          type: array
          title: Warnings
        explanation:
          anyOf:
          - type: string
          - type: 'null'
          title: Explanation
        obstacles:
          items:
            type: string
          type: array
          title: Obstacles
          description: 'The propositions the task forbids everywhere (p with !p a conjunct of a top-level
            invariant G χ): the regions labelled with one are obstacles, as the simulation''s ''obstacles''
            verdict takes them by default.'
          examples:
          - - obs
        diagnosis:
          anyOf:
          - $ref: '#/components/schemas/DiagnosisOut'
          - type: 'null'
          description: 'Infeasible answers: the failing part, reach times, minimal relaxations.'
      additionalProperties: false
      type: object
      required:
      - status
      - formula
      - initial_region
      - shape
      - statistics
      - warnings
      title: PlanResponse
      description: A plan (status 'feasible') or the reason there is none ('infeasible').
    PlanStatisticsOut:
      properties:
        components:
          type: integer
          title: Components
          description: Temporal subformulas (automaton components).
        clocks:
          type: integer
          title: Clocks
        acceptance_sets:
          type: integer
          title: Acceptance Sets
        network_states:
          type: integer
          title: Network States
          description: Automaton states stepped on the fly.
        product_states:
          type: integer
          title: Product States
        product_edges:
          type: integer
          title: Product Edges
        seconds:
          type: number
          title: Seconds
      additionalProperties: false
      type: object
      required:
      - components
      - clocks
      - acceptance_sets
      - network_states
      - product_states
      - product_edges
      - seconds
      title: PlanStatisticsOut
      description: Sizes and times.
    PreviewRequest:
      properties:
        workspace:
          $ref: '#/components/schemas/WorkspaceIn'
        picture:
          type: string
          enum:
          - png
          - svg
          - none
          title: Picture
          description: 'A picture of the regions from above: png, svg, or none.'
          default: svg
      additionalProperties: false
      type: object
      required:
      - workspace
      title: PreviewRequest
      description: A workspace to preview, and the picture format.
      examples:
      - picture: svg
        workspace:
          cells:
          - 4
          - 4
          l0: '0.5'
          l_hat: '1.5'
          labels:
            '10':
            - obs
            '14':
            - green
            '5':
            - blue
            '6':
            - obs
    PreviewResponse:
      properties:
        planar:
          type: boolean
          title: Planar
        side:
          type: number
          title: Side
          description: Cell side D = 2 l_hat + 2 l0 (m).
        regions:
          items:
            $ref: '#/components/schemas/RegionOut'
          type: array
          title: Regions
        propositions:
          items:
            type: string
          type: array
          title: Propositions
        picture_media_type:
          anyOf:
          - type: string
          - type: 'null'
          title: Picture Media Type
        picture:
          anyOf:
          - type: string
          - type: 'null'
          title: Picture
          description: 'The picture: SVG text, or PNG as base64.'
      additionalProperties: false
      type: object
      required:
      - planar
      - side
      - regions
      - propositions
      title: PreviewResponse
      description: The regions of a workspace, their labels and adjacency, and a picture.
    Problem:
      properties:
        type:
          type: string
          title: Type
          description: Stable URI of the error kind.
        title:
          type: string
          title: Title
          description: Short summary of the error kind.
        status:
          type: integer
          title: Status
          description: The HTTP status code.
        detail:
          type: string
          title: Detail
          description: What happened, for this request.
        instance:
          anyOf:
          - type: string
          - type: 'null'
          title: Instance
          description: The request path.
      additionalProperties: true
      type: object
      required:
      - type
      - title
      - status
      - detail
      title: Problem
      description: An RFC 9457 problem details object.
    ReachOut:
      properties:
        proposition:
          type: string
          title: Proposition
        time:
          anyOf:
          - type: number
          - type: 'null'
          title: Time
          description: 'Earliest time (s) at which a region labelled with it is entered, over regions
            that keep the propositional invariants (G !p); null: never.'
          examples:
          - 25.0
        time_exact:
          anyOf:
          - type: string
          - type: 'null'
          title: Time Exact
          description: The same time, exact.
        region:
          anyOf:
          - type: integer
          - type: 'null'
          title: Region
          description: The region reached first.
        time_ignoring_invariants:
          anyOf:
          - type: number
          - type: 'null'
          title: Time Ignoring Invariants
          description: The same earliest time (s) over every region.
      additionalProperties: false
      type: object
      required:
      - proposition
      - time
      - time_exact
      - region
      - time_ignoring_invariants
      title: ReachOut
      description: How early a goal proposition can be reached from the start.
    RegionOut:
      properties:
        id:
          type: integer
          title: Id
          description: The stable region id (1-based).
        index:
          items:
            type: integer
          type: array
          title: Index
          description: Grid index, x fastest (0-based).
        center:
          items:
            type: number
          type: array
          title: Center
          description: Centre (m), x, y, z.
        lower:
          items:
            type: number
          type: array
          title: Lower
          description: Lower corner of the cell (m).
        upper:
          items:
            type: number
          type: array
          title: Upper
          description: Upper corner of the cell (m), excluded.
        labels:
          items:
            type: string
          type: array
          title: Labels
        neighbours:
          items:
            type: integer
          type: array
          title: Neighbours
          description: Ids of the face-adjacent regions.
      additionalProperties: false
      type: object
      required:
      - id
      - index
      - center
      - lower
      - upper
      - labels
      - neighbours
      title: RegionOut
      description: One region of the partition.
    RelaxationOut:
      properties:
        kind:
          type: string
          enum:
          - factor
          - increase
          - deadline
          title: Kind
          description: '''factor'': every deadline times ''value''; ''increase'': every deadline plus
            ''value'' s; ''deadline'': only deadline ''deadline'', raised to ''value'' s.'
        value:
          type: number
          title: Value
          examples:
          - 1.25
        value_exact:
          type: string
          title: Value Exact
        deadline:
          anyOf:
          - type: integer
          - type: 'null'
          title: Deadline
        bounds:
          items:
            $ref: '#/components/schemas/RelaxedBoundOut'
          type: array
          title: Bounds
        formula:
          type: string
          title: Formula
          description: The relaxed task, in ASCII.
          examples:
          - G !obs & F[0,25] green
        run:
          $ref: '#/components/schemas/RunOut'
        objective:
          $ref: '#/components/schemas/ObjectiveOut'
      additionalProperties: false
      type: object
      required:
      - kind
      - value
      - value_exact
      - bounds
      - formula
      - run
      - objective
      title: RelaxationOut
      description: The least relaxation of one family that has a plan, and that plan.
    RelaxedBoundOut:
      properties:
        deadline:
          type: integer
          title: Deadline
          description: Index into 'deadlines'.
        bound:
          type: number
          title: Bound
          description: The relaxed (closed) upper bound (s).
        bound_exact:
          type: string
          title: Bound Exact
      additionalProperties: false
      type: object
      required:
      - deadline
      - bound
      - bound_exact
      title: RelaxedBoundOut
      description: One deadline's bound in a relaxation.
    RunIn:
      properties:
        prefix:
          items:
            $ref: '#/components/schemas/VisitIn'
          type: array
          maxItems: 100000
          minItems: 1
          title: Prefix
        cycle:
          items:
            $ref: '#/components/schemas/VisitIn'
          type: array
          maxItems: 100000
          minItems: 1
          title: Cycle
        period:
          anyOf:
          - type: integer
          - type: number
          - type: string
          title: Period
          description: Seconds between copies of the cycle.
        period_exact:
          anyOf:
          - type: string
          - type: 'null'
          title: Period Exact
          description: The same period, exact.
      additionalProperties: false
      type: object
      required:
      - prefix
      - cycle
      - period
      title: RunIn
      description: 'A timed run: the prefix, then the cycle repeated every period (as in a plan).'
    RunOut:
      properties:
        prefix:
          items:
            $ref: '#/components/schemas/VisitOut'
          type: array
          title: Prefix
        cycle:
          items:
            $ref: '#/components/schemas/VisitOut'
          type: array
          title: Cycle
        period:
          type: number
          title: Period
          description: Seconds between copies of the cycle.
        period_exact:
          type: string
          title: Period Exact
      additionalProperties: false
      type: object
      required:
      - prefix
      - cycle
      - period
      - period_exact
      title: RunOut
      description: 'A timed run: the prefix, then the cycle repeated every period.'
    SamplesOut:
      properties:
        t:
          items:
            type: number
          type: array
          title: T
          description: Times (s).
        p_O:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: P O
          description: Object position x, y, z (m).
        eta_O:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: Eta O
          description: Object roll, pitch, yaw (rad, ZYX).
        p_d:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: P D
          description: Desired position (m).
        eta_d:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: Eta D
          description: Desired orientation (rad).
        e_s:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: E S
        rho_s:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: Rho S
        xi_s:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: Xi S
        e_v:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: E V
        rho_v:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: Rho V
        xi_v:
          items:
            items:
              anyOf:
              - type: number
              - type: 'null'
            type: array
          type: array
          title: Xi V
        u:
          items:
            items:
              items:
                anyOf:
                - type: number
                - type: 'null'
              type: array
            type: array
          type: array
          title: U
          description: Per agent, the inputs u_i (6) per row.
        region:
          items:
            type: integer
          type: array
          title: Region
          description: 'Region holding p_O (0: outside the grid).'
        transition:
          items:
            type: integer
          type: array
          title: Transition
          description: Index of the transition of each row.
      additionalProperties: false
      type: object
      required:
      - t
      - p_O
      - eta_O
      - p_d
      - eta_d
      - e_s
      - rho_s
      - xi_s
      - e_v
      - rho_v
      - xi_v
      - u
      - region
      - transition
      title: SamplesOut
      description: 'The traces at the sample rate: one row per time of ``t``.'
    SimulationRequest:
      properties:
        plan:
          anyOf:
          - $ref: '#/components/schemas/PlanRequest'
          - type: 'null'
          description: Plan this task, then simulate its run.
        run:
          anyOf:
          - $ref: '#/components/schemas/RunIn'
          - type: 'null'
          description: Or simulate this run (needs workspace).
        workspace:
          anyOf:
          - $ref: '#/components/schemas/WorkspaceIn'
          - type: 'null'
          description: The workspace of an explicit run.
        initial:
          anyOf:
          - $ref: '#/components/schemas/InitialIn'
          - type: 'null'
          description: 'Explicit run: the object''s initial position (default: at rest at the centre of
            the first region).'
        formula:
          anyOf:
          - type: string
          - type: 'null'
          title: Formula
          description: 'Explicit run: the MITL task to verify the execution against.'
        cycles:
          type: integer
          maximum: 100000.0
          minimum: 1.0
          title: Cycles
          description: Copies of the cycle executed.
          default: 1
        settings:
          $ref: '#/components/schemas/SimulationSettingsIn'
        max_duration_s:
          anyOf:
          - type: number
            exclusiveMinimum: 0.0
          - type: 'null'
          title: Max Duration S
          description: Refuse (or fail) a simulation longer than this (simulated s); at most the server's
            limit, which is also the default.
      additionalProperties: false
      type: object
      title: SimulationRequest
      description: 'A task to plan first (``plan``) or a run to execute (``run`` with its ``workspace``),

        the number of cycle repetitions, the simulation settings and a cap on simulated time.'
      examples:
      - cycles: 1
        plan:
          formula: G[0,inf) !obs & F[0,50] (green & F[0,20] blue)
          initial:
            position:
            - '1.6'
            - '2'
            - '0.44'
          transitions:
            duration: '5'
          workspace:
            cells:
            - 4
            - 4
            l0: '0.5'
            l_hat: '1.5'
            labels:
              '10':
              - obs
              '14':
              - green
              '5':
              - blue
              '6':
              - obs
        settings:
          sample_rate: 20
          seed: 0
    SimulationResult:
      properties:
        plan:
          anyOf:
          - $ref: '#/components/schemas/PlanResponse'
          - type: 'null'
          description: The plan made first (null when a run was given).
        simulated_time:
          type: number
          title: Simulated Time
          description: Seconds of simulated time requested.
        execution:
          $ref: '#/components/schemas/ExecutionOut'
        outcome:
          $ref: '#/components/schemas/JobOutcome'
          description: What the execution found (also on the job).
        warnings:
          items:
            type: string
          type: array
          title: Warnings
          description: The execution's warnings (as in its summary).
      additionalProperties: false
      type: object
      required:
      - plan
      - simulated_time
      - execution
      - outcome
      title: SimulationResult
      description: The result of a simulation job.
    SimulationSettingsIn:
      properties:
        sample_rate:
          type: number
          maximum: 1000.0
          exclusiveMinimum: 0.0
          title: Sample Rate
          description: Samples per second (Hz).
          default: 20.0
        profile:
          type: string
          enum:
          - quintic
          - cubic
          - linear
          title: Profile
          description: Timing law of the desired trajectory along each transition.
          default: quintic
        seed:
          type: integer
          maximum: 9.223372036854776e+18
          minimum: 0.0
          title: Seed
          description: Seed of the disturbances.
          default: 0
        gains:
          $ref: '#/components/schemas/GainsIn'
        options:
          $ref: '#/components/schemas/ControllerOptionsIn'
        object:
          anyOf:
          - $ref: '#/components/schemas/ObjectIn'
          - type: 'null'
          description: 'Default: the paper''s rod.'
        agents:
          anyOf:
          - items:
              $ref: '#/components/schemas/AgentIn'
            type: array
            maxItems: 16
            minItems: 1
          - type: 'null'
          title: Agents
          description: 'The agents holding the object, 1 to 16. Left out: the paper''s three with its
            load shares 0.5 / 0.35 / 0.15. Given: each agent''s grasp, masses and load share (equal shares
            when none is given).'
          examples:
          - - grasp:
                offset:
                - -0.2
                - 0
                - 0
            - grasp:
                offset:
                - 0.2
                - 0
                - 0
                orientation:
                - 0
                - 0
                - 3.141592653589793
        obstacles:
          anyOf:
          - items:
              type: string
              maxLength: 200
              minLength: 1
            type: array
          - type: 'null'
          title: Obstacles
          description: 'Propositions whose regions must never be touched (the ''obstacles'' verdict).
            Default: those the formula forbids everywhere, i.e. p in a top-level invariant G !p or G (!p
            & !q ...); ''obs'' when there is no formula.'
        max_input_force:
          type: number
          exclusiveMinimum: 0.0
          title: Max Input Force
          description: Warn when an agent's peak force ||f_i|| is above this (N); only a warning, never
            applied.
          default: 100.0
        include_samples:
          type: boolean
          title: Include Samples
          description: 'Include the sampled traces in the result (large: 50 + 6 N numbers per sample for
            N agents).'
          default: false
        plots:
          type: boolean
          title: Plots
          description: Render the plots (workspace, tracking, tube, inputs, funnels).
          default: true
        plot_formats:
          items:
            type: string
            enum:
            - png
            - svg
          type: array
          maxItems: 2
          minItems: 1
          title: Plot Formats
          description: 'Formats of the plots: PNG by default; add ''svg'' to get SVGs too.'
        plant:
          type: string
          enum:
          - lumped
          - mujoco
          title: Plant
          description: 'The plant: ''lumped'' (the agents as task-space bodies, the paper''s coupled equations,
            integrated by Radau) or ''mujoco'' (the robots of ''robots'' and the object in the MuJoCo
            physics engine, grasps as welds, joint torques J_i^T u_i; adds the joint-space verdicts, the
            joint trajectories and, with ''plots'', scene_k.png stills and animation.gif).'
          default: lumped
        robots:
          type: string
          enum:
          - paper
          - arm6
          title: Robots
          description: 'With plant ''mujoco'': ''paper'' (the paper''s mobile manipulator: a platform
            moving in x-y and yaw, two joints, three links; 5 actuated DOF) or ''arm6'' (a 6-joint arm
            on a holonomic base; 9 DOF).'
          default: paper
        timestep:
          type: number
          maximum: 0.01
          minimum: 1.0e-05
          title: Timestep
          description: 'With plant ''mujoco'': the engine''s fixed step (s); the funnel is checked at
            every step.'
          default: 0.0005
      additionalProperties: false
      type: object
      title: SimulationSettingsIn
      description: 'How to simulate: samples, timing law, gains, options, the disturbance seed, the plant.'
    SolverTotalsOut:
      properties:
        steps:
          type: integer
          title: Steps
        nfev:
          type: integer
          title: Nfev
        njev:
          type: integer
          title: Njev
        nlu:
          type: integer
          title: Nlu
        outside_evaluations:
          type: integer
          title: Outside Evaluations
      additionalProperties: false
      type: object
      required:
      - steps
      - nfev
      - njev
      - nlu
      - outside_evaluations
      title: SolverTotalsOut
      description: Solver work over the whole run.
    Spellings:
      properties:
        ascii:
          type: string
          title: Ascii
        unicode:
          type: string
          title: Unicode
        latex:
          type: string
          title: Latex
      additionalProperties: false
      type: object
      required:
      - ascii
      - unicode
      - latex
      title: Spellings
      description: A formula printed in each style.
    SummaryOut:
      properties:
        ok:
          type: boolean
          title: Ok
          description: Every verdict holds and MITL is not violated.
        verdicts:
          items:
            $ref: '#/components/schemas/VerdictOut'
          type: array
          title: Verdicts
        mitl:
          $ref: '#/components/schemas/MitlOut'
        peak_inputs:
          items:
            $ref: '#/components/schemas/PeakInputOut'
          type: array
          title: Peak Inputs
        force_ratios:
          items:
            $ref: '#/components/schemas/ForceRatioOut'
          type: array
          title: Force Ratios
        net_wrench_residual:
          anyOf:
          - type: number
          - type: 'null'
          title: Net Wrench Residual
        max_abs_ez:
          anyOf:
          - type: number
          - type: 'null'
          title: Max Abs Ez
          description: max |e_z| (m).
        solver:
          $ref: '#/components/schemas/SolverTotalsOut'
        simulated_time:
          type: number
          title: Simulated Time
          description: Seconds simulated.
        wall_time:
          type: number
          title: Wall Time
          description: Seconds it took.
        real_time_factor:
          anyOf:
          - type: number
          - type: 'null'
          title: Real Time Factor
        failure:
          anyOf:
          - $ref: '#/components/schemas/FailureOut'
          - type: 'null'
        warnings:
          items:
            type: string
          type: array
          title: Warnings
          description: Near misses worth a look (a funnel margin below 1e-3, a peak force over settings.max_input_force),
            each naming a fix.
      additionalProperties: false
      type: object
      required:
      - ok
      - verdicts
      - mitl
      - peak_inputs
      - force_ratios
      - net_wrench_residual
      - max_abs_ez
      - solver
      - simulated_time
      - wall_time
      - real_time_factor
      - failure
      title: SummaryOut
      description: The run's verdicts and figures.
    TimedLetter:
      additionalProperties: false
      description: One position of a timed word.
      properties:
        labels:
          description: Propositions that hold.
          items:
            maxLength: 200
            minLength: 1
            type: string
          title: Labels
          type: array
        time:
          anyOf:
          - type: integer
          - type: number
          - type: string
          description: Time stamp (s); the first is 0, then increasing.
          title: Time
      required:
      - time
      title: TimedLetter
      type: object
    TransitionOut:
      properties:
        index:
          type: integer
          title: Index
        from:
          type: integer
          title: From
          description: Region id.
        to:
          type: integer
          title: To
          description: Region id.
        t0:
          type: number
          title: T0
        t1:
          type: number
          title: T1
        completed:
          type: boolean
          title: Completed
        rho_s0:
          items:
            type: number
          type: array
          title: Rho S0
          description: Pose funnel's start (6).
        rho_v0:
          items:
            type: number
          type: array
          title: Rho V0
          description: Velocity funnel's start (6).
        solver:
          $ref: '#/components/schemas/TransitionSolverOut'
        verdicts:
          items:
            $ref: '#/components/schemas/VerdictOut'
          type: array
          title: Verdicts
      additionalProperties: false
      type: object
      required:
      - index
      - from
      - to
      - t0
      - t1
      - completed
      - rho_s0
      - rho_v0
      - solver
      - verdicts
      title: TransitionOut
      description: One executed transition, ``from`` -> ``to`` over [t0, t1] (s).
    TransitionSolverOut:
      properties:
        steps:
          type: integer
          title: Steps
        nfev:
          type: integer
          title: Nfev
        njev:
          type: integer
          title: Njev
        nlu:
          type: integer
          title: Nlu
        outside_evaluations:
          type: integer
          title: Outside Evaluations
        wall_time:
          type: number
          title: Wall Time
      additionalProperties: false
      type: object
      required:
      - steps
      - nfev
      - njev
      - nlu
      - outside_evaluations
      - wall_time
      title: TransitionSolverOut
      description: Solver work on one transition.
    TransitionsIn:
      properties:
        duration:
          anyOf:
          - anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          - type: 'null'
          title: Duration
          description: Uniform δt (s) of every transition, unless given per edge.
          default: '5'
        durations:
          items:
            $ref: '#/components/schemas/EdgeDuration'
          type: array
          maxItems: 100000
          title: Durations
        stay:
          anyOf:
          - anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          - type: 'null'
          title: Stay
          description: Adds a self-loop of this duration (s) to every region (not in the paper).
      additionalProperties: false
      type: object
      title: TransitionsIn
      description: Durations δt of the transitions between adjacent regions (s).
    VerdictOut:
      properties:
        name:
          type: string
          title: Name
          description: '''initial'', ''funnel_s'', ''funnel_v'', ''tube'', ''containment'', ''arrival'',
            ''obstacles'', ''completed'', ...'
        holds:
          type: boolean
          title: Holds
        margin:
          anyOf:
          - type: number
          - type: 'null'
          title: Margin
          description: How far from failing, in 'unit'; null when it does not apply.
        unit:
          type: string
          title: Unit
          description: '''m'', ''1'' (normalised errors), or '''' (none).'
        at:
          anyOf:
          - type: number
          - type: 'null'
          title: At
          description: The worst instant (s).
        detail:
          type: string
          title: Detail
          description: Where or what (the worst DOF, the regions, ...).
        first_failure:
          anyOf:
          - type: number
          - type: 'null'
          title: First Failure
          description: When it first failed (s); null while it holds.
      additionalProperties: false
      type: object
      required:
      - name
      - holds
      - margin
      - unit
      - at
      - detail
      title: VerdictOut
      description: One checked property, with its margin (positive when it holds).
    VerifyRequest:
      additionalProperties: false
      description: 'A timed word (finite, or a lasso: prefix then a loop repeated every period).'
      examples:
      - formula: F[0,50] green
        loop:
        - labels: []
          time: '30'
        period: '5'
        word:
        - labels: []
          time: '0'
        - labels:
          - green
          time: '25'
      properties:
        formula:
          description: The MITL formula.
          title: Formula
          type: string
        word:
          description: The (prefix of the) word.
          items:
            $ref: '#/components/schemas/TimedLetter'
          maxItems: 100000
          minItems: 1
          title: Word
          type: array
        loop:
          anyOf:
          - items:
              $ref: '#/components/schemas/TimedLetter'
            maxItems: 100000
            type: array
          - type: 'null'
          description: Positions repeated forever after the word (lasso); omit for a finite word.
          title: Loop
        period:
          anyOf:
          - anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          - type: 'null'
          description: 'Lasso: time between copies of the loop (s); > the loop''s span.'
          title: Period
      required:
      - formula
      - word
      title: VerifyRequest
      type: object
    VerifyResponse:
      properties:
        verdict:
          type: string
          enum:
          - satisfied
          - violated
          - undetermined
          title: Verdict
        kind:
          type: string
          enum:
          - lasso
          - finite
          title: Kind
        formula:
          type: string
          title: Formula
        explanation:
          type: string
          title: Explanation
      additionalProperties: false
      type: object
      required:
      - verdict
      - kind
      - formula
      - explanation
      title: VerifyResponse
      description: The verdict of the formula on the word.
    VisitIn:
      properties:
        region:
          type: integer
          minimum: 1.0
          title: Region
          description: Region id.
        time:
          anyOf:
          - type: integer
          - type: number
          - type: string
          title: Time
          description: Time (s).
        time_exact:
          anyOf:
          - type: string
          - type: 'null'
          title: Time Exact
          description: The same time, exact.
        labels:
          anyOf:
          - items:
              type: string
              maxLength: 200
              minLength: 1
            type: array
          - type: 'null'
          title: Labels
          description: Ignored (from the workspace).
        center:
          anyOf:
          - items:
              type: number
            type: array
          - type: 'null'
          title: Center
          description: Ignored (from the workspace).
      additionalProperties: false
      type: object
      required:
      - region
      - time
      title: VisitIn
      description: 'A visit of the run, as ``POST /v1/plans`` returns it (labels and centre are recomputed

        from the workspace; ``time_exact`` wins over ``time`` when both are given).'
    VisitOut:
      properties:
        region:
          type: integer
          title: Region
          description: Region id.
        time:
          type: number
          title: Time
          description: Time (s).
        time_exact:
          type: string
          title: Time Exact
          description: The same time, exact (a decimal or p/q).
        labels:
          items:
            type: string
          type: array
          title: Labels
          description: Propositions true in the region.
        center:
          items:
            type: number
          type: array
          title: Center
          description: The region's centre (m), x, y, z.
      additionalProperties: false
      type: object
      required:
      - region
      - time
      - time_exact
      - labels
      - center
      title: VisitOut
      description: The object in a region at a time.
    WaitingOut:
      properties:
        stay:
          type: number
          title: Stay
          description: 'The stay loops'' duration (s): transitions.stay.'
        stay_exact:
          type: string
          title: Stay Exact
        run:
          $ref: '#/components/schemas/RunOut'
        objective:
          $ref: '#/components/schemas/ObjectiveOut'
      additionalProperties: false
      type: object
      required:
      - stay
      - stay_exact
      - run
      - objective
      title: WaitingOut
      description: 'The plan once every region has a stay loop: the task needs waiting.'
    WorkspaceIn:
      properties:
        cells:
          items:
            type: integer
            minimum: 1.0
          type: array
          maxItems: 3
          minItems: 2
          title: Cells
          description: 'Cells along x, y (planar: x-y squares, height held) or x, y, z (3-D).'
        l_hat:
          anyOf:
          - type: integer
            minimum: 0.0
          - type: number
            minimum: 0.0
          - type: string
            pattern: ^\s*\+?[0-9.]
            description: Decimal text, >= 0.
          title: L Hat
          description: 'L̂ (m): bound on the distance from the object''s centre to any point of the object-agents
            system.'
        l0:
          anyOf:
          - type: integer
            exclusiveMinimum: 0.0
          - type: number
            exclusiveMinimum: 0.0
          - type: string
            pattern: ^\s*\+?[0-9.]
            description: Decimal text, > 0.
          title: L0
          description: 'l0 (m): margin, > 0; cell side D = 2 l_hat + 2 l0.'
        origin:
          items:
            anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          type: array
          maxItems: 3
          minItems: 3
          title: Origin
          description: Lower corner of the grid (m).
        numbering:
          type: string
          enum:
          - boustrophedon
          - row-major
          title: Numbering
          description: 'Region ids from 1: the paper''s boustrophedon order (consecutive ids adjacent)
            or row-major.'
          default: boustrophedon
        height:
          anyOf:
          - anyOf:
            - type: integer
            - type: number
            - type: string
            description: A number; decimal text such as "0.1" is kept exact (at most max_number_digits
              digits and an exponent within max_number_exponent).
          - type: 'null'
          title: Height
          description: 'Planar grids: the object''s height (m); default origin z + l_hat + l0.'
        labels:
          additionalProperties:
            items:
              type: string
              maxLength: 200
              minLength: 1
            type: array
          type: object
          title: Labels
          description: Atomic propositions by region id (keys are ids).
        label_boxes:
          items:
            $ref: '#/components/schemas/LabelBox'
          type: array
          maxItems: 1000
          title: Label Boxes
        label_points:
          items:
            $ref: '#/components/schemas/LabelPoint'
          type: array
          maxItems: 1000
          title: Label Points
      additionalProperties: false
      type: object
      required:
      - cells
      - l_hat
      - l0
      title: WorkspaceIn
      description: A workspace partitioned into cells of side D = 2 l_hat + 2 l0 (the paper's partition).
      examples:
      - cells:
        - 4
        - 4
        l0: '0.5'
        l_hat: '1.5'
        labels:
          '10':
          - obs
          '14':
          - green
          '5':
          - blue
          '6':
          - obs
    WrenchLimitIn:
      properties:
        force:
          anyOf:
          - type: number
            exclusiveMinimum: 0.0
          - type: 'null'
          title: Force
          description: 'Bound on ||f_i|| (N); none: no bound.'
        torque:
          anyOf:
          - type: number
            exclusiveMinimum: 0.0
          - type: 'null'
          title: Torque
          description: Bound on ||tau_i|| (N m).
      additionalProperties: false
      type: object
      title: WrenchLimitIn
      description: Per-agent bounds, checked (a verdict) but never applied.
  securitySchemes:
    bearer:
      type: http
      scheme: bearer
      description: 'Authorization: Bearer <MITL_API_KEY>'
    apiKey:
      type: apiKey
      in: header
      name: X-API-Key
      description: 'X-API-Key: <MITL_API_KEY>'
tags:
- name: formulas
  description: Parse MITL formulas.
- name: workspaces
  description: Preview partitioned workspaces.
- name: automata
  description: Timed Büchi automata of formulas, exported.
- name: plans
  description: Plan timed runs that satisfy MITL tasks.
- name: verify
  description: Check timed words against formulas.
- name: simulations
  description: Simulate timed runs, as jobs.
- name: jobs
  description: Follow, cancel and delete jobs; results, plots.
- name: examples
  description: The paper's scenario as request bodies.
- name: health
  description: Liveness, readiness, metrics.
