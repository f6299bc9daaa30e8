# reward_server: see the component's README in docs/.
