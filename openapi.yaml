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
      summary: Healthz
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
      summary: Readyz
      description: 'Readiness: the grammar is loaded and the service takes requests.'
      operationId: ready
      responses:
        '200':
          description: Successful Response
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - health
      summary: Metrics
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
      summary: Parse Route
      description: 'Parse an MITL formula: its syntax tree, spellings, negation normal form and facts.'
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
              schema:
                $ref: '#/components/schemas/Problem'
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
components:
  schemas:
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
tags:
- name: formulas
  description: Parse MITL formulas.
- name: health
  description: Liveness, readiness, metrics.
