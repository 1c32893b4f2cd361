# What the agent sees from its pose (msg_docs/observation.md#view); directions relative to the heading.
string item    # the object at the agent's own intersection; '' for none
Line forward
Line left
Line right
Line behind
