"""``law-nav report``: regenerate docs/RESULTS.md (and docs/results.json) from the shipped models.

Every number is measured here by ``law_nav.evaluate`` on the models under --models; the paper's
numbers and the other systems are quoted from Mei, Bansal & Walter (AAAI 2016), Tables 1 and 3.
Where ``<models>/vdev-zh`` (or ``vtest-zh``) exists, the Mandarin models trained with
``law-nav train --lang zh`` are measured too and shown beside English. Where ``<models>/vdev-speaker``
(or ``vdev-zh-speaker``) exists, the beam is also reranked by those speakers (``law-nav evaluate
--speaker DIR --speaker-weight sweep``: the weight chosen on each fold's validation split).
"""
