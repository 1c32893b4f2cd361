"""law_nav: Listen, Attend, and Walk (Mei, Bansal & Walter, AAAI 2016) as a ROS 2 node stack."""
