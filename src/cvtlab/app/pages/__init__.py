"""The pages of the web app, one module each: ``PATH``, ``NAME``, ``layout(context, store)``
and ``register(app, context)`` (its callbacks). The callbacks' work is in plain functions of
the same module, so that the tests call them without a browser."""
