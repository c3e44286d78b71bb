# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""std_srvs: the part roby_log_bridge uses (the package ships no annotations)."""
