#!/usr/bin/env bash
# Start a throw-away PostgreSQL server for the logbook tests and print its URL.
#
#   export CVTLAB_TEST_POSTGRES_URL="$(bash scripts/ci_postgres.sh)"
#
# Run as root on Debian (CI, a developer's machine). Installs the Debian package
# `postgresql` if no server binaries are found, then runs a private cluster (initdb + pg_ctl
# as the `postgres` user) in $CVTLAB_PG_ROOT (default /tmp/cvtlab-postgres) on 127.0.0.1,
# port $CVTLAB_PG_PORT (default: 55432, or the next free port), so it never touches the
# machine's own clusters. Creates the role and database `cvtlab_test` (password
# `cvtlab_test`). Idempotent: when that cluster is already running it only makes sure of the
# role and database and prints the URL again. Only the URL goes to stdout; progress goes to
# stderr. Stop it with: runuser -u postgres -- "$PGBIN/pg_ctl" -D "$CVTLAB_PG_ROOT/data" stop
set -euo pipefail

ROOT="${CVTLAB_PG_ROOT:-/tmp/cvtlab-postgres}"
DATA="$ROOT/data"
SOCKETS="$ROOT/sockets"
NAME=cvtlab_test
PASSWORD=cvtlab_test

say() { echo "ci_postgres: $*" >&2; }

find_bin() {
    local dir
    dir="$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)"
    if [ -n "$dir" ] && [ -x "$dir/initdb" ] && [ -x "$dir/pg_ctl" ]; then
        echo "$dir"
    fi
}

PGBIN="$(find_bin)"
if [ -z "$PGBIN" ]; then
    if [ "$(id -u)" -ne 0 ]; then
        say "PostgreSQL is not installed and this is not root: cannot apt-get install it"
        exit 1
    fi
    say "installing PostgreSQL (Debian package postgresql)"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q >&2
    apt-get install -y -q postgresql >&2
    PGBIN="$(find_bin)"
    if [ -z "$PGBIN" ]; then
        say "apt-get installed postgresql but no initdb/pg_ctl under /usr/lib/postgresql/*/bin"
        exit 1
    fi
fi

# initdb and the server refuse to run as root: run them as the postgres user.
as_postgres() {
    if [ "$(id -u)" -eq 0 ]; then
        runuser -u postgres -- "$@"
    else
        "$@"
    fi
}

port_is_free() {
    python3 - "$1" <<'EOF'
import socket, sys
with socket.socket() as probe:
    try:
        probe.bind(("127.0.0.1", int(sys.argv[1])))
    except OSError:
        sys.exit(1)
EOF
}

running() {
    [ -f "$DATA/postmaster.pid" ] && as_postgres "$PGBIN/pg_ctl" -D "$DATA" status >/dev/null 2>&1
}

mkdir -p "$ROOT"
cd "$ROOT"  # the postgres user may not be allowed into the caller's folder
if [ "$(id -u)" -eq 0 ]; then
    chown postgres:postgres "$ROOT"
fi

if running; then
    PORT="$(cat "$ROOT/port")"
    say "already running on port $PORT ($DATA)"
else
    if [ ! -f "$DATA/PG_VERSION" ]; then
        say "creating a cluster in $DATA"
        as_postgres mkdir -p "$DATA" "$SOCKETS"
        as_postgres "$PGBIN/initdb" -D "$DATA" -U postgres --auth-local=trust \
            --auth-host=scram-sha-256 --encoding=UTF8 --no-instructions >&2
    fi
    as_postgres mkdir -p "$SOCKETS"
    PORT="${CVTLAB_PG_PORT:-55432}"
    if [ -z "${CVTLAB_PG_PORT:-}" ]; then
        while ! port_is_free "$PORT"; do
            PORT=$((PORT + 1))
        done
    fi
    echo "$PORT" > "$ROOT/port"
    say "starting PostgreSQL ($PGBIN) on 127.0.0.1:$PORT"
    as_postgres "$PGBIN/pg_ctl" -D "$DATA" -l "$ROOT/server.log" -w -t 60 \
        -o "-p $PORT -k $SOCKETS -c listen_addresses=127.0.0.1" start >&2
fi

psql_admin() {
    as_postgres "$PGBIN/psql" -h "$SOCKETS" -p "$PORT" -U postgres -d postgres -v ON_ERROR_STOP=1 \
        -qtA "$@"
}

if [ "$(psql_admin -c "SELECT 1 FROM pg_roles WHERE rolname = '$NAME'")" != "1" ]; then
    say "creating role $NAME"
    psql_admin -c "CREATE ROLE $NAME LOGIN PASSWORD '$PASSWORD'"
fi
if [ "$(psql_admin -c "SELECT 1 FROM pg_database WHERE datname = '$NAME'")" != "1" ]; then
    say "creating database $NAME"
    psql_admin -c "CREATE DATABASE $NAME OWNER $NAME"
fi

echo "postgresql+psycopg://$NAME:$PASSWORD@127.0.0.1:$PORT/$NAME"
