nav_msgs/OccupancyGrid map
