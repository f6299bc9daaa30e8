# proposer: see the component's README in docs/.
