"""Physics of the CVT (layer 4 of docs/architecture.md): force balances, belt closure, capacity,
losses.

Functions take plain SI floats or numpy arrays and broadcast; scalars in give ``float`` out.
They know belts and sheaves, not flyweights or helices (those laws live in
:mod:`cvtlab.parts`). Modules:

* :mod:`cvtlab.physics.belt` -- centrifugal tension, sheave thrust from the belt tension,
  the loaded Euler/capstan creep closure (tensions, active arc, required primary clamp),
  torque capacity and slip margin.
"""
