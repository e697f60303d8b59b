"""Where the wall time goes, how far the env is from SUMO's own speed, and what parallel processes buy.

    python experiments/bench.py [--seconds 3600] [--peer sumo-rl] [--instructions] [--skip SECTION ...]

One invocation prints eight sections (each measurement in its own fresh process, so its peak
memory is its own):

modes     On four networks whose inputs are made at benchmark time (the thesis grid on its test
          demand; a light two-way grid with turn lanes and a random network from ``netgenerate``
          with ``randomTrips.py`` trips; SUMO's spider network) and, with ``--peer``, RESCO's
          grid4x4, arterial4x4 and cologne8 that ship with sumo-rl, all under 5 s decisions, 3 s yellow, 10/60 s min/max
          green and no warm-up: simulated seconds per wall second, share of wall time inside
          SUMO's own ``simulationStep``, Python cost per agent decision and peak RSS of
            SUMO alone (the network's programs, nothing but ``simulationStep``),
            the env under Max Pressure and with random actions, each beside its replay: bare SUMO
              (no subscriptions, no outputs) replaying the run's recorded steps and signal states,
              the true limit (target: env at most 1.25x the replay, Python < 25 us per decision),
            with ``--peer sumo-rl``, sumo-rl 1.4.5's ``SumoEnvironment`` (gym dict interface,
              libsumo, SUMO_HOME set for it alone) with random actions under the same rules
              (target: this env at least 1.2x its speed, the median over ``--peer-pairs`` pairs
              of runs of the same episode, this env's and the peer's in turn; beside it the most
              any env reading every vehicle could be ahead: the peer's wall time over the replay
              of the pair's env run that reads the env's subscription, the median over the pairs),
            one episode of S2R2L training with the thesis configuration, its simulation in the
              learners' process so that SUMO's step is timed, learners one after another and
              batched (target >= 85 % in SUMO's step), and greedy evaluation of the learners it
              produced (>= 90 %).
scaling   Square grids of 2 x 2 to 12 x 12 under Max Pressure at the same demand per entrance
          as the 4 x 4 test schedule: cost per simulated second and per agent, peak RSS.
memory    Peak RSS of a 16-agent S2R2L training episode whose 16 replay buffers are full
          (1e5 transitions each, thesis size); target < 2 GB.
parallel  A sweep of independent runs with 1 and 2 local worker processes (target >= 1.8x),
          and S2R2L training with K = 1 and K = 2 simulation workers.
cluster   A real Ray cluster on this machine (``ray start --head`` on 127.0.0.1 and a second node
          joined with ``ray start --address``, one CPU each): the sweep sent to it with
          ``--address`` against one local worker; both nodes are stopped at the end.
training  A tuned S2R2L training on the thesis grid (16 learners, 20000 s episodes) and
          the maps' chosen configuration (``results/resco-search/chosen.json``, else ``resco-dqn``)
          on each benchmark map under its protocol (fetched at first use): wall time
          of the last training episode per 1000 simulated s, over SUMO alone on that episode
          (target for the thesis grid: at most 1.4x); the thesis grid also as runs trained before
          pipelining and batched updates were the defaults, for the gain; SUMO's step and the
          env's whole step inside the one-process run (the floor of a pipelined training).
zones     On the thesis grid and the same maps, with random actions: one context subscription per
          junction around the detection zones against the env's one subscription of every
          vehicle, both read at every step of one episode: vehicles read, milliseconds per
          reading, and whether every zone reading is equal.
race      The tuned S2R2L training on the thesis grid (and the maps' chosen configuration on
          ``--race-maps``),
          validating every ``--race-every`` episodes: the training minutes until the first
          validation trip delay at or below Max Pressure's on the same validation episode.

With ``--instructions`` (valgrind on the PATH), a ninth section after the modes section:

instructions  The modes section's SUMO-alone, random-action and (with ``--peer``) peer runs on the same
          networks, counted in machine instructions under valgrind's cachegrind (each episode's
          process less the same process over one control step), with this env's lead over the peer
          held against the same 1.2x: a figure that does not move with a shared machine's speed.
          With the peer, also the read floor counted the same way (bare SUMO replaying the env's
          run and reading its vehicle subscription) and the peer's count over it.

Every episode is timed whole, except SUMO's loading of the network and routes at the start (a
one-off per episode, not a per-step cost). Quote the ratios of one run: this machine is noisy.

The measurements and their tables live in ``sb3_tsc/benchmark/``, one module per section.
"""

import sys

from sb3_tsc.benchmark import main, make_parser

__all__ = ["main", "make_parser"]

if __name__ == "__main__":
    sys.exit(main())
