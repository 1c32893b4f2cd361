"""What the tests share: the process runner, live graphs, tiny model factories, samplers, routes."""
