"""Speed benchmarks of the testbed (``testbed bench NAME``): each measures ratios against a baseline timed in the
same run (raw ``mj_step``, a reference implementation, the paper's figure); listed in ``scenarios.registry``."""
