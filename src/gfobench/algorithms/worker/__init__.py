"""The one worker: a solve in a process of its own, under the alarm (algorithms/alarm.py).

The process and its one receive/death/timeout/kill loop (``process``), what travels on its
pipe (``messages``), a timed solve and the grid's request, served by one algorithm's
worker under hard limits (``solves``), the fork server's warm load (``preload``) and
``gfobench.solve(..., isolate=True)`` (``isolated``).  It knows no experiment: the
benchmark's requests (bench/workers/) are dataclasses with their own ``serve`` method.
"""
