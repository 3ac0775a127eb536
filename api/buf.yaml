# buf's lint and breaking-change rules for the public API (tests/api's
# api_buf_lint runs `buf lint api`). Two of STANDARD's rules contradict the
# API's resource-oriented design and are left out: Create and Get return
# the resource itself (AIP-131, AIP-133), so one message (Session,
# Reservation) answers several rpcs, and is named after what it is, not
# after an rpc. Services are named by the plural of their resource
# (Sessions, Reservations), the suffix that names them. The health protocol
# is gRPC's standard file, whose names are not ours to change.
version: v1
lint:
  use:
    - STANDARD
  except:
    - RPC_RESPONSE_STANDARD_NAME
    - RPC_REQUEST_RESPONSE_UNIQUE
  service_suffix: s
  ignore:
    - grpc/health/v1/health.proto
breaking:
  use:
    - FILE
