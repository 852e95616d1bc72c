"""Motion-planning library for the approach leaves: a time-sliced OMPL joint-space planner
(``joint_planner``) and the bare OMPL loop the planning benchmark compares it with (``bare``)."""
