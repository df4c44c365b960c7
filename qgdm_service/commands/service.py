"""``qgdm serve | query | status``: run a replica of the service, ask it, inspect it."""

from __future__ import annotations

import argparse
import json
import logging
import re
import sys

import msgspec

from ..service import log
from ..service.transport import (
    DEFAULT_ENDPOINT,
    DEFAULT_NAMESPACE,
    MODES,
    ConfigError,
    SessionError,
    build_config,
    plain_endpoints_beyond_loopback,
)
from . import fail, read_input

NAMESPACE = re.compile(r"^[A-Za-z0-9_.-]+(/[A-Za-z0-9_.-]+)*$")
EXIT_UNREACHABLE = 3


def register(sub: argparse._SubParsersAction) -> None:
    serve = sub.add_parser(
        "serve",
        help="run one replica of the decision service on Zenoh",
        description="Serve decisions on <ns>/decide and <ns>/replica/<id>/decide, status on "
        "<ns>/status, liveliness on <ns>/alive/<id>. Default: a Zenoh peer listening on "
        f"{DEFAULT_ENDPOINT} only, multicast scouting off. SIGINT/SIGTERM drain and exit 0.",
    )
    _zenoh_options(serve, listen=True)
    serve.add_argument("--replica-id", help="this replica's id (default: random 6 hex digits)")
    serve.add_argument(
        "--log-level", choices=log.LEVELS, default="info", help="events logged on stderr"
    )
    serve.add_argument(
        "--drain-timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="seconds to finish in-flight requests on shutdown (default 5)",
    )
    serve.add_argument(
        "--cpu-latency-us",
        type=int,
        metavar="US",
        help="while serving, ask every CPU of the machine to wake within US microseconds "
        "(Linux PM QoS, /dev/cpu_dma_latency; needs write access, usually root): a request "
        "then does not wait for idle cores to leave deep sleep, at the cost of power "
        "(docs/deployment.md). Default: not asked",
    )
    serve.add_argument(
        "--insecure",
        action="store_true",
        help="allow listening beyond loopback without TLS (anyone who can reach the port can "
        "then serve and query: see the secure deployment in docs/deployment.md)",
    )
    serve.set_defaults(func=run_serve)

    query = sub.add_parser(
        "query",
        help="send one world state to the running service and print its decision",
        description="Print the decision JSON on stdout; a rejected input prints the error JSON "
        "on stderr (exit 2); no replica answering within --timeout exits 3.",
    )
    query.add_argument("file", nargs="?", default="-", help="world-state JSON, or - for stdin")
    _zenoh_options(query, listen=False)
    query.add_argument(
        "--timeout", type=float, default=2.0, metavar="S", help="deadline in s (default 2)"
    )
    query.set_defaults(func=run_query)

    status = sub.add_parser(
        "status",
        help="print the status JSON of every live replica",
        description="One JSON array of status objects (replica, uptime, requests, errors, "
        "in-flight, latency). Exit 3 if no replica answers within --timeout.",
    )
    _zenoh_options(status, listen=False)
    status.add_argument(
        "--timeout", type=float, default=1.0, metavar="S", help="deadline in s (default 1)"
    )
    status.set_defaults(func=run_status)


def _zenoh_options(parser: argparse.ArgumentParser, listen: bool) -> None:
    parser.add_argument(
        "--connect",
        action="append",
        metavar="ENDPOINT",
        help="Zenoh endpoint to connect to (repeatable; overrides the config file's)"
        + ("" if listen else f"; default {DEFAULT_ENDPOINT}"),
    )
    if listen:
        parser.add_argument(
            "--listen",
            action="append",
            metavar="ENDPOINT",
            help=f"Zenoh endpoint to listen on (repeatable; default {DEFAULT_ENDPOINT})",
        )
    parser.add_argument("--mode", choices=MODES, help="Zenoh mode (default peer)")
    parser.add_argument(
        "--zenoh-config",
        metavar="FILE",
        help="Zenoh JSON5 config file (default $ZENOH_CONFIG); the other options override "
        "only the settings they name",
    )
    parser.add_argument(
        "--namespace", default=DEFAULT_NAMESPACE, help=f"key prefix (default {DEFAULT_NAMESPACE})"
    )


def _bad_namespace(namespace: str) -> str | None:
    if NAMESPACE.match(namespace):
        return None
    return f"--namespace {namespace!r}: use letters, digits, '_', '.', '-' and '/' separators"


def run_serve(args: argparse.Namespace) -> int:
    from ..service.cpu_latency import CpuLatencyError, held_cpu_latency
    from ..service.server import REPLICA_ID, new_replica_id, serve

    problem = _bad_namespace(args.namespace)
    if problem:
        return fail("serve", problem)
    replica_id = args.replica_id or new_replica_id()
    if not REPLICA_ID.match(replica_id):
        return fail("serve", f"--replica-id {replica_id!r}: use 1-64 letters, digits, _ . -")
    if not args.drain_timeout >= 0:
        return fail("serve", "--drain-timeout must be >= 0")
    import zenoh

    log.configure(args.log_level)
    zenoh.try_init_log_from_env()  # Zenoh's own logs only on request (RUST_LOG)
    try:
        config = build_config(
            mode=args.mode,
            listen=args.listen,
            connect=args.connect,
            config_file=args.zenoh_config,
            default_listen=[DEFAULT_ENDPOINT],
        )
        exposed = plain_endpoints_beyond_loopback(config)
        if exposed and not args.insecure:
            return fail(
                "serve",
                f"refusing to listen on {', '.join(exposed)} without TLS: use tls/ endpoints "
                "with certificates (docs/deployment.md, 'Secure deployment'), or --insecure",
            )
        with held_cpu_latency(args.cpu_latency_us):
            if args.cpu_latency_us is not None:
                log.event(logging.INFO, "cpu_latency_held", microseconds=args.cpu_latency_us)
            return serve(config, replica_id, args.namespace, args.drain_timeout)
    except (ConfigError, CpuLatencyError) as exc:
        return fail("serve", str(exc))


def _client(args: argparse.Namespace):
    from ..service.client import QGDMClient

    if not args.timeout > 0:
        raise ConfigError("--timeout must be positive")
    problem = _bad_namespace(args.namespace)
    if problem:
        raise ConfigError(problem)
    return QGDMClient(
        connect=args.connect,
        timeout=args.timeout,
        namespace=args.namespace,
        fallback=False,
        mode=args.mode,
        zenoh_config=args.zenoh_config,
    )


def run_query(args: argparse.Namespace) -> int:
    from ..service.client import DecisionError, ServiceUnavailable

    raw = read_input(args.file, "query")
    if raw is None:
        return 2
    try:
        with _client(args) as client:
            decision = client.decide(raw)
    except SessionError as exc:  # client mode: no router to connect to
        print(f"qgdm query: no qgdm service reachable: {exc}", file=sys.stderr)
        return EXIT_UNREACHABLE
    except ConfigError as exc:
        return fail("query", str(exc))
    except DecisionError as exc:
        sys.stderr.write(msgspec.json.encode(exc.error).decode() + "\n")
        return 2
    except ServiceUnavailable as exc:
        print(f"qgdm query: {exc}", file=sys.stderr)
        return EXIT_UNREACHABLE
    print(msgspec.json.encode(decision).decode())
    return 0


def run_status(args: argparse.Namespace) -> int:
    try:
        with _client(args) as client:
            replicas = client.status()
    except SessionError as exc:
        print(f"qgdm status: no qgdm service reachable: {exc}", file=sys.stderr)
        return EXIT_UNREACHABLE
    except ConfigError as exc:
        return fail("status", str(exc))
    print(json.dumps(replicas, indent=2))
    if not replicas:
        print(
            f"qgdm status: no replica answered within {args.timeout:g} s "
            f"(namespace {args.namespace!r})",
            file=sys.stderr,
        )
        return EXIT_UNREACHABLE
    return 0
