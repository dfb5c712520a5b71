# Placeholder until the designer lands (issue 3).
add_library(jointnet_designer INTERFACE)
add_library(jointnet::designer ALIAS jointnet_designer)
