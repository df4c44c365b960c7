"""``qgdm-cosim``: the decision service driving egos through SUMO traffic (libsumo).

Rooms: :mod:`.session` (the one seeded libsumo simulation of a process), :mod:`.network` (SUMO
lane -> schema lane, road facts), :mod:`.state` (SUMO -> WorldState), :mod:`.control` (decision
-> SUMO commands; irrational drivers), :mod:`.runner` (ego trips, rows, network summary),
:mod:`.cli`. Networks and demand files live in ``networks/`` (see its README).
"""
