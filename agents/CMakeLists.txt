# Placeholder until the runtime lands (issue 4).
