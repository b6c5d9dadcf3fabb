"""The first logbook schema: setups, entries, conditions, runs, entry tags.

Revision ID: 0001
Revises:
Create Date: 2026-12-15
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "setups",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("hash", sa.String(64), nullable=False),
        sa.Column("name", sa.Text(), nullable=False),
        sa.Column("toml", sa.Text(), nullable=False),
        sa.Column("created", sa.DateTime(), nullable=False),
        sa.UniqueConstraint("hash", name="uq_setups_hash"),
    )
    op.create_table(
        "entries",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("setup_id", sa.Integer(), sa.ForeignKey("setups.id", name="fk_entries_setup"),
                  nullable=False),
        sa.Column("when", sa.DateTime(), nullable=False),
        sa.Column("when_precision", sa.String(8), nullable=False),
        sa.Column("note", sa.Text(), nullable=False),
        sa.Column("created", sa.DateTime(), nullable=False),
        sa.CheckConstraint("when_precision IN ('date', 'time')",
                           name="ck_entries_when_precision"),
    )
    op.create_index("ix_entries_setup_id", "entries", ["setup_id"])
    op.create_index("ix_entries_when", "entries", ["when"])
    op.create_table(
        "conditions",
        sa.Column("entry_id", sa.Integer(),
                  sa.ForeignKey("entries.id", ondelete="CASCADE", name="fk_conditions_entry"),
                  primary_key=True),
        sa.Column("place", sa.Text()),
        sa.Column("altitude_m", sa.Float()),
        sa.Column("air_temperature_k", sa.Float()),
        sa.Column("surface", sa.Text()),
        sa.Column("snow", sa.String(20)),
        sa.Column("driver", sa.Text()),
        sa.Column("notes", sa.Text()),
    )
    op.create_table(
        "runs",
        sa.Column("id", sa.Integer(), primary_key=True),
        sa.Column("entry_id", sa.Integer(),
                  sa.ForeignKey("entries.id", ondelete="CASCADE", name="fk_runs_entry"),
                  nullable=False),
        sa.Column("kind", sa.String(16), nullable=False),
        sa.Column("name", sa.String(255), nullable=False),
        sa.Column("format", sa.String(64), nullable=False),
        sa.Column("content", sa.LargeBinary(), nullable=False),
        sa.Column("sha256", sa.String(64), nullable=False),
        sa.Column("size_bytes", sa.Integer(), nullable=False),
        sa.Column("read_options", sa.JSON(), nullable=False),
        sa.Column("metrics", sa.JSON(), nullable=False),
        sa.Column("summary", sa.JSON(), nullable=False),
        sa.CheckConstraint("kind IN ('log', 'simulation')", name="ck_runs_kind"),
        sa.UniqueConstraint("entry_id", "name", name="uq_runs_entry_name"),
    )
    op.create_index("ix_runs_entry_id", "runs", ["entry_id"])
    op.create_table(
        "entry_tags",
        sa.Column("entry_id", sa.Integer(),
                  sa.ForeignKey("entries.id", ondelete="CASCADE", name="fk_entry_tags_entry"),
                  primary_key=True),
        sa.Column("tag", sa.String(100), primary_key=True),
    )


def downgrade() -> None:
    op.drop_table("entry_tags")
    op.drop_index("ix_runs_entry_id", table_name="runs")
    op.drop_table("runs")
    op.drop_table("conditions")
    op.drop_index("ix_entries_when", table_name="entries")
    op.drop_index("ix_entries_setup_id", table_name="entries")
    op.drop_table("entries")
    op.drop_table("setups")
