"""First drafts of the Fetch controllers: the first code reply of each recorded dialogue
(``torchrl_rlingua/llm/dialogues/Fetch*.json``), shipped as the tasks' ``"draft"`` controller variant
(``rlingua controller FetchPush --variant draft``). Each module's docstring says what is wrong with
it and its measured success alone."""
