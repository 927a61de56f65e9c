"""The algorithm contract: the Algorithm base and its Context, the online-SAC base, the registry of methods and
the one config resolver."""
