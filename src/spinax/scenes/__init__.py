"""Benchmark scenes: functions returning a body, an initial state, a time span and a reference."""

from .del_valle import del_valle_cylinder as del_valle_cylinder
